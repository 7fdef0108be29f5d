# A training run of the learned planner (docs/training.md) with podman-compose
# or docker compose: the learner and rollout workers, each in a container of
# comap:latest, on the fleet's network made beforehand:
#   COMAP_DOMAIN=7 podman-compose -f deploy/compose.training.yaml -p comap-training up -d
#   podman-compose -f deploy/compose.training.yaml -p comap-training down
# The learner runs until its updates are done; started again, it resumes from
# the last checkpoint of its run on the volume comap-training-runs
# (COMAP_TRAINING_VOLUME names another). The run's
# config is COMAP_TRAINING_CONFIG (default: config/default.yaml, every key
# at its default). A fleet's planner on the same domain with --planner neural
# (deploy/compose.yaml, COMAP_PLANNER=neural) follows each new policy.
x-comap: &comap
  image: comap:latest
  environment:
    COMAP_DOMAIN: ${COMAP_DOMAIN:-7}
  networks: [fleet]

services:
  trainer:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "trainer"], interval: 30s, timeout: 15s, retries: 3}
    volumes:
      - runs:/var/lib/comap/runs
      - ${COMAP_TRAINING_CONFIG:-../config/default.yaml}:/etc/comap/config.yaml:ro
    command:
      - sh
      - -c
      - |
        run=/var/lib/comap/runs/neural
        if [ -f "$$run/checkpoint.pt" ]; then
          exec comap-trainer --resume "$$run" --min-workers ${COMAP_MIN_WORKERS:-2}
        else
          exec comap-trainer --out "$$run" --config /etc/comap/config.yaml --min-workers ${COMAP_MIN_WORKERS:-2}
        fi
  worker-1:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "worker-1"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-rollout", "--id", "1", "--threads", "1"]  # on services/health as worker-1
  worker-2:
    <<: *comap
    healthcheck: {test: ["CMD", "comap", "status", "--wait", "5", "--expect", "worker-2"], interval: 30s, timeout: 15s, retries: 3}
    command: ["comap-rollout", "--id", "2", "--threads", "1"]  # on services/health as worker-2

volumes:
  runs:
    name: ${COMAP_TRAINING_VOLUME:-comap-training-runs}

networks:
  fleet:
    external: true
    name: ${COMAP_NETWORK:-comap}
