#!/usr/bin/env bash
# Starts a one-node Slurm cluster on this machine (no systemd needed), for
# tests of distributed tournaments and for small farms on one big host.
#   eval "$(tools/slurm/start-cluster.sh)"     # exports SLURM_CONF
#   tools/slurm/stop-cluster.sh                # stops it (pid files)
# Installs slurmctld slurmd slurm-client munge (Debian, --no-install-recommends)
# when missing. State, logs, the munge key and socket live in
# $PITWALL_SLURM_DIR (default /tmp/pitwall-slurm). Ports: $PITWALL_SLURM_PORT
# (slurmctld, default 6817) and the next one (slurmd). CPUs: $PITWALL_SLURM_CPUS
# (default 2). Everything but the final export line goes to stderr.
set -euo pipefail
D=${PITWALL_SLURM_DIR:-/tmp/pitwall-slurm}
PORT=${PITWALL_SLURM_PORT:-6817}
CPUS=${PITWALL_SLURM_CPUS:-2}
NODE=$(hostname -s)
log() { echo "start-cluster: $*" >&2; }

need=()
for prog in slurmctld slurmd sbatch munged; do command -v "$prog" >/dev/null 2>&1 || need+=("$prog"); done
if ((${#need[@]})); then
  log "installing slurmctld slurmd slurm-client munge (missing: ${need[*]})"
  SUDO=; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq >&2
  $SUDO apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >&2
fi

alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
mkdir -p "$D/state" "$D/spool" "$D/munge"
chmod 700 "$D/munge"

# munge: its own key and socket.
if ! alive "$D/munge/munged.pid"; then
  [ -f "$D/munge/munge.key" ] || { dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none; chmod 400 "$D/munge/munge.key"; }
  munged --force --key-file="$D/munge/munge.key" --socket="$D/munge/munge.socket" --pid-file="$D/munge/munged.pid" \
    --log-file="$D/munge/munged.log" --seed-file="$D/munge/munged.seed" >&2
fi

USER_NAME=$(id -un)
cat >"$D/slurm.conf" <<CONF
# One-node Slurm cluster written by tools/slurm/start-cluster.sh
ClusterName=pitwall
SlurmctldHost=$NODE(127.0.0.1)
SlurmUser=$USER_NAME
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge/munge.socket
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
MpiDefault=none
ReturnToService=2
MaxArraySize=100001
MaxJobCount=200000
MinJobAge=600
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$D/slurm.conf

alive "$D/slurmctld.pid" || slurmctld -f "$SLURM_CONF" >&2
alive "$D/slurmd.pid" || slurmd -f "$SLURM_CONF" >&2

# Ready when the node is idle (or at least responding).
for _ in $(seq 1 100); do
  state=$(sinfo -h -n "$NODE" -o %T 2>/dev/null | head -1 || true)
  case "$state" in
    idle|mixed|allocated) log "node $NODE is $state; SLURM_CONF=$SLURM_CONF"; echo "export SLURM_CONF=$SLURM_CONF"; exit 0 ;;
  esac
  sleep 0.2
done
log "the node did not become idle (state '${state:-none}'); logs: $D/slurmctld.log $D/slurmd.log"
tail -5 "$D/slurmctld.log" "$D/slurmd.log" >&2 || true
exit 1
