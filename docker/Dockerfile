# pitwall image: the platform built from this repository on Debian 12, for
# running races and tournaments on machines without a build (e.g. a
# Kubernetes Indexed Job). Build from the repository root:
#   docker build -f docker/Dockerfile -t pitwall .
#   docker run --rm -v $PWD/out:/src/out pitwall --config configs/race-2v2-complex.race --out out/race
FROM debian:12-slim
WORKDIR /src
COPY . /src
RUN bash -c 'source tools/setup.sh && build --target pitwall-server pitwall-agent pitwall-race pitwall-render pitwall-tournament' \
    && rm -rf /var/lib/apt/lists/*
ENTRYPOINT ["/src/build/bin/pitwall-race"]
