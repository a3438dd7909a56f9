# The ctf1 fleet as containers: a router, the world and one robot, on one network (compose v2).
#   mkdir -p runs/compose && SWARM_UID=$(id -u) SWARM_GID=$(id -g) docker compose -f docker/compose.yaml up --build
# Ctrl-C stops every container. The world writes runs/compose/$RUN_NAME (default "ctf1"): its
# arena picture and world_state.json; a world that compose restarts, or a later `up` with the
# same RUN_NAME, goes on from that snapshot (`swarm world --resume`). The router listens on
# 127.0.0.1:${SWARM_PORT:-7447} of the host: `swarm status` / `swarm view` attach there. To let
# other machines in, publish it on an interface they reach (SWARM_BIND=0.0.0.0) — it is then an
# unauthenticated router on that network; use secure mode (README, "Secure mode") for that.
name: swarm-ctf1

x-swarm: &swarm
  image: hetswarm:latest
  pull_policy: never
  user: "${SWARM_UID:-1000}:${SWARM_GID:-1000}"
  networks: [fleet]
  stop_grace_period: 20s

services:
  router:
    <<: *swarm
    build:
      context: ..
      dockerfile: docker/Dockerfile
    pull_policy: build
    command: ["router", "--listen", "tcp/0.0.0.0:7447"]
    ports: ["${SWARM_BIND:-127.0.0.1}:${SWARM_PORT:-7447}:7447"]
    restart: unless-stopped

  world:
    <<: *swarm
    command: ["world", "configs/ctf1.toml", "--connect", "tcp/router:7447", "--realtime",
              "--run-dir", "/runs/${RUN_NAME:-ctf1}", "--resume"]
    volumes: ["../runs/compose:/runs"]
    depends_on: [router]
    restart: on-failure

  robot-r1:
    <<: *swarm
    command: ["robot", "configs/ctf1.toml", "--id", "r1", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

networks:
  fleet: {}
