# One image, three roles; the command picks one:
#   pantomime serve --config /etc/pantomime/service.toml   (the service: REST, MAVSDK, Zenoh client)
#   pantomime sim run ...                                   (a simulated vehicle, for trying it out)
#   pantomime publish ...                                   (a tracker replaying recordings)
# The Zenoh router is the upstream image (eclipse/zenoh), see compose.yaml.
# Build from the repository root: docker build -f docker/Dockerfile -t pantomime .
FROM python:3.11-slim

# tini is PID 1: it forwards SIGTERM to pantomime and reaps children. (Every pantomime
# command also stops cleanly on SIGTERM by itself, tested as PID 1 in tests/docker.)
RUN apt-get update \
    && apt-get install -y --no-install-recommends tini \
    && rm -rf /var/lib/apt/lists/*

# mavsdk 4 and eclipse-zenoh ship manylinux wheels (x86_64 and aarch64) with their native
# parts inside, so no compiler or system packages are needed.
WORKDIR /opt/pantomime
COPY pyproject.toml README.md LICENSE ./
COPY recogniser recogniser
COPY contract contract
COPY tracker tracker
COPY sim sim
COPY service service
COPY evaluation evaluation
COPY cli cli
RUN pip install --no-cache-dir ".[sim,service]" \
    && useradd --create-home --uid 10001 pantomime

# The synthetic behaviour library is generated at start (seeded); a flown library can be
# mounted and named with PANTOMIME_LIBRARY=/data/library.
USER pantomime
WORKDIR /home/pantomime
ENTRYPOINT ["tini", "--", "pantomime"]
CMD ["serve", "--config", "/etc/pantomime/service.toml"]
