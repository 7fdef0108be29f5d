# comap's services with podman-compose or docker compose, each in a container
# of its own from comap:latest (./dev image), on a network made beforehand:
#   podman network create comap
#   COMAP_DOMAIN=7 podman-compose -f deploy/compose.yaml -p comap up -d
#   podman-compose -f deploy/compose.yaml -p comap down
# The simulator, the mapping service and its hot standby, the global planner.
# Everything a run is set by comes from the environment: COMAP_DOMAIN (every
# service reads it), COMAP_SCENE, COMAP_SEED, COMAP_PLANNER, COMAP_SIM_MODE,
# COMAP_NETWORK. Each service's healthcheck is `comap status --expect NAME`
# (its instance on services/health). The image's profile is lan.xml (UDP, multicast discovery, no
# shared memory). A robot's own process (comap-robot) joins from outside the
# project like any participant: the same domain, on a network that reaches
# this one (a container on it, or the host with a profile for its bridge).
x-comap: &comap
  image: comap:latest
  environment:
    COMAP_DOMAIN: ${COMAP_DOMAIN:-7}
  networks: [fleet]

services:
  sim:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "sim"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-sim", "--scene", "${COMAP_SCENE:-gibson-small:1}", "--seed", "${COMAP_SEED:-11}",
              "--mode", "${COMAP_SIM_MODE:-lockstep}"]
  mapping:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "mapping"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-mapping", "--name", "mapping", "--strength", "100"]
  mapping-standby:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "mapping-standby"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-mapping", "--name", "mapping-standby", "--strength", "50"]
  planner:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "planner"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-planner", "--planner", "${COMAP_PLANNER:-coscan}", "--seed", "${COMAP_SEED:-11}"]

networks:
  fleet:
    external: true
    name: ${COMAP_NETWORK:-comap}
