# The ctf1 fleet as containers: a router, the world and one robot, on one network.
# Run from the repository root:  docker compose -f docker/compose.yaml up --build
# Larger fleets: add robot services (one per robot id of the config) the same way.
name: swarm-ctf1

x-swarm: &swarm
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: hetswarm:latest
  networks: [fleet]

services:
  router:
    <<: *swarm
    command: ["router", "--listen", "tcp/0.0.0.0:7447"]
    ports: ["7447:7447"]

  world:
    <<: *swarm
    command: ["world", "configs/ctf1.toml", "--connect", "tcp/router:7447",
              "--realtime", "--run-dir", "/runs"]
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
