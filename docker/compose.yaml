# pantomime on one host: docker compose -f docker/compose.yaml --profile sim --profile scripted up
# (docker/README.md: the secrets to create first, the same roles on several hosts, PX4 SITL.)
name: pantomime

x-image: &image
  image: pantomime:latest

secrets:
  zenoh-users:  # user:password lines: pantomime router --new-users ... (docker/README.md)
    file: ./secrets/zenoh-users

networks:
  field:
    ipam:
      config:
        - subnet: 172.30.0.0/24  # fixed, so PX4 SITL can be told the service's address

services:
  router:  # the upstream Zenoh router: only users in the users file get in (zenohd.json5)
    image: eclipse/zenoh:1.10.2
    command: ["-c", "/etc/zenoh/zenohd.json5"]
    volumes:
      - ./zenohd.json5:/etc/zenoh/zenohd.json5:ro
    secrets:
      - zenoh-users
    ports:
      - "7447:7447"  # trackers and dashboards on other hosts, with their credentials
    networks: [field]

  service:
    <<: *image
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["serve", "--config", "/etc/pantomime/service.toml"]
    environment:
      PANTOMIME_TOKEN: ${PANTOMIME_TOKEN:?set PANTOMIME_TOKEN to a secret of 8 or more characters}
      PANTOMIME_ZENOH_PASSWORD: ${PANTOMIME_ZENOH_PASSWORD:?the pantomime user's password in secrets/zenoh-users}
    volumes:
      - ./service.toml:/etc/pantomime/service.toml:ro
    ports:
      - "127.0.0.1:8000:8000"  # REST, this host only
      - "14540:14540/udp"  # MAVLink from a vehicle on another host
    depends_on: [router]
    networks:
      field:
        ipv4_address: 172.30.0.10

  sim:  # the simulated vehicle (or --profile px4 for PX4 SITL instead)
    <<: *image
    profiles: ["sim"]
    command: ["sim", "run", "--host", "service", "--base-port", "14540", "--ready-after", "3.5"]
    depends_on: [service]
    networks: [field]

  px4:  # PX4 SITL (Gazebo, headless), sending its API link to the service's 14540
    image: jonasvautherin/px4-gazebo-headless:1.14.3
    profiles: ["px4"]
    command: ["172.30.0.10"]
    depends_on: [service]
    networks: [field]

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
      - tcp/router:7447
      - --zenoh-user
      - tracker
    environment:
      PANTOMIME_ZENOH_PASSWORD: ${PANTOMIME_TRACKER_PASSWORD:?the tracker user's password in secrets/zenoh-users}
    depends_on: [router, service]
    networks: [field]
