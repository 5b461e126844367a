# A pitwall tournament as a Kubernetes Indexed Job: completion index i runs
# array task i (`pitwall-tournament --run-task i`: races [i*batch, (i+1)*batch)
# of the schedule), every pod writing its races' records into one shared
# volume; then the aggregation Job builds the table and charts there.
#
#   docker build -f docker/Dockerfile -t pitwall .        # push it where the cluster pulls from
#   build/bin/pitwall-tournament --spec SPEC --out /tmp/plan --plan-only   # prints "N races in T array tasks"
#   set spec.completions below to T (and the spec in the ConfigMap to SPEC), then
#   kubectl apply -f docker/k8s-tournament.yaml -l 'step!=aggregate'   # spec, volume, race Job
#   kubectl wait --for=condition=complete job/pitwall-tournament --timeout=24h
#   kubectl apply -f docker/k8s-tournament.yaml -l step=aggregate      # the table and charts
#
# Each pod computes the same schedule from the spec (it is deterministic) and
# writes OUT/schedule.json atomically; a pod that is retried (backoffLimitPerIndex)
# skips the races it already finished (resume; backoffLimitPerIndex needs
# Kubernetes 1.29+, drop it and maxFailedIndexes on older clusters). One race = one server + 4 agent
# processes in the pod, on a DDS domain of its own (loopback inside the pod).
#
# DDS Security: `make_keystore: "encrypt"` in the spec (as below) makes one
# keystore for the run in /out/keystore (the first pod makes it, the others
# use it; docs/security.md); `keystore: "/keys"` with a Secret mounted there
# takes a given one instead.
#
# The image of docker/Dockerfile builds pitwall-server, pitwall-agent,
# pitwall-race and pitwall-render; the command below builds pitwall-tournament
# in the pod when the image lacks it (once per pod, a minute or two). Adding
# pitwall-tournament to the Dockerfile's build targets removes that step.
apiVersion: v1
kind: ConfigMap
metadata:
  name: pitwall-tournament-spec
data:
  tournament.txtpb: |
    name: "k8s"
    make_keystore: "encrypt"
    teams { name: "cautious" controller: "lane-follower" params { key: "max_speed" value: "10" } params { key: "grip_margin" value: "0.7" } }
    teams { name: "aggressive" controller: "lane-follower" params { key: "grip_margin" value: "0.95" } params { key: "follow_gap" value: "3" } }
    teams { name: "mcts-pursuit" controller: "mcts-pursuit" }
    teams { name: "fixed-lqng" controller: "fixed-lqng" }
    teams { name: "mcts-lqng" controller: "mcts-lqng" }
    tracks { track: "/src/tracks/oval.track" }
    tracks { track: "/src/tracks/complex.track" }
    races_per_pairing: 48
    base_seed: 2026
    mode: MODE_LOCKSTEP
    batch: 8
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: pitwall-tournament-out
spec:
  accessModes: ["ReadWriteMany"]       # every pod writes its races here
  resources:
    requests:
      storage: 20Gi                    # about 10 MB of replay and logs per race
---
apiVersion: batch/v1
kind: Job
metadata:
  name: pitwall-tournament
  labels: {app: pitwall, step: races}
spec:
  completionMode: Indexed
  completions: 120                     # = array tasks: 960 races / batch 8
  parallelism: 16
  backoffLimitPerIndex: 1              # a lost pod is retried once; its finished races are skipped
  maxFailedIndexes: 10
  template:
    metadata:
      labels: {app: pitwall, step: races}
    spec:
      restartPolicy: Never
      containers:
        - name: races
          image: pitwall:latest
          imagePullPolicy: IfNotPresent
          workingDir: /src
          command: ["/bin/bash", "-c"]
          args:
            - |
              set -e
              if [ ! -x build/bin/pitwall-tournament ]; then
                source tools/setup.sh && build --target pitwall-tournament
              fi
              exec build/bin/pitwall-tournament --spec /spec/tournament.txtpb --out /out --run-task "$JOB_COMPLETION_INDEX"
          resources:
            requests: {cpu: "2", memory: 1Gi}   # a server and four agents
            limits: {memory: 2Gi}
          volumeMounts:
            - {name: spec, mountPath: /spec, readOnly: true}
            - {name: out, mountPath: /out}
      volumes:
        - name: spec
          configMap: {name: pitwall-tournament-spec}
        - name: out
          persistentVolumeClaim: {claimName: pitwall-tournament-out}
---
# The aggregation step: run after the Job above has completed
# (kubectl wait ..., then kubectl apply -f docker/k8s-tournament.yaml -l step=aggregate).
# Reads /out/races/*/result.json, writes /out/report.{md,csv,json} and /out/chart-*.svg.
apiVersion: batch/v1
kind: Job
metadata:
  name: pitwall-tournament-aggregate
  labels: {app: pitwall, step: aggregate}
spec:
  completions: 1
  backoffLimit: 2
  template:
    metadata:
      labels: {app: pitwall, step: aggregate}
    spec:
      restartPolicy: Never
      containers:
        - name: aggregate
          image: pitwall:latest
          imagePullPolicy: IfNotPresent
          workingDir: /src
          command: ["/bin/bash", "-c"]
          args:
            - |
              set -e
              if [ ! -x build/bin/pitwall-tournament ]; then
                source tools/setup.sh && build --target pitwall-tournament
              fi
              exec build/bin/pitwall-tournament --spec /spec/tournament.txtpb --out /out --aggregate
          volumeMounts:
            - {name: spec, mountPath: /spec, readOnly: true}
            - {name: out, mountPath: /out}
      volumes:
        - name: spec
          configMap: {name: pitwall-tournament-spec}
        - name: out
          persistentVolumeClaim: {claimName: pitwall-tournament-out}
