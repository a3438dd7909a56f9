# `make docker-demo`: six robots that learn and imitate (configs/demo.toml, §8.6.1's field) as
# containers — a router, the world, one container per robot and the live view — at real time.
#   mkdir -p runs/compose && SWARM_UID=$(id -u) SWARM_GID=$(id -g) docker compose -f docker/compose.demo.yaml up --build
# then open http://127.0.0.1:${VIEW_PORT:-8080}/ . Ctrl-C stops every container. Ports, run
# directory and restarts as in compose.yaml (router on 127.0.0.1:${SWARM_PORT:-7447}).
name: swarm-demo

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
    command: ["world", "configs/demo.toml", "--connect", "tcp/router:7447", "--realtime",
              "--run-dir", "/runs/${RUN_NAME:-demo}", "--resume"]
    volumes: ["../runs/compose:/runs"]
    depends_on: [router]
    restart: on-failure

  robot-r1:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r1", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  robot-r2:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r2", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  robot-r3:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r3", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  robot-r4:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r4", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  robot-r5:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r5", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  robot-r6:
    <<: *swarm
    command: ["robot", "configs/demo.toml", "--id", "r6", "--connect", "tcp/router:7447",
              "--realtime"]
    depends_on: [router]
    restart: always

  view:
    <<: *swarm
    command: ["view", "--connect", "tcp/router:7447", "--config", "configs/demo.toml",
              "--host", "0.0.0.0", "--port", "8080"]
    ports: ["${VIEW_BIND:-127.0.0.1}:${VIEW_PORT:-8080}:8080"]
    depends_on: [router]
    restart: unless-stopped

networks:
  fleet: {}
