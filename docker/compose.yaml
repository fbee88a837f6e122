# pantomime on one host: docker compose -f docker/compose.yaml --profile scripted up
# (docker/README.md: the same roles on several hosts.)
name: pantomime

x-image: &image
  image: pantomime:latest

services:
  service:
    <<: *image
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["serve", "--config", "/etc/pantomime/service.toml"]
    environment:
      PANTOMIME_TOKEN: ${PANTOMIME_TOKEN:?set PANTOMIME_TOKEN to a secret of 8 or more characters}
    volumes:
      - ./service.toml:/etc/pantomime/service.toml:ro
    ports:
      - "127.0.0.1:8000:8000"  # REST, this host only
      - "7447:7447"  # Zenoh router, for trackers on other hosts
      - "14540:14540/udp"  # MAVLink from a vehicle on another host

  sim:
    <<: *image
    command: ["sim", "run", "--host", "service", "--base-port", "14540", "--ready-after", "3.5"]
    depends_on: [service]

  tracker:
    <<: *image
    profiles: ["scripted"]
    command:
      - publish
      - --scripted
      - take_off,hover,circle,summon,land
      - --loop
      - "100"
      - --user
      - alice
      - --mode
      - client
      - --connect
      - tcp/service:7447
    depends_on: [service]
