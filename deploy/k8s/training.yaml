# A training run of the learned planner (docs/training.md) on Kubernetes, or
# here with `podman kube play`:
#   podman kube play --network comap deploy/k8s/training.yaml
#   podman kube down deploy/k8s/training.yaml
#   kubectl apply -f deploy/k8s/training.yaml
# The learner, comap-trainer, is a Pod that runs until its updates are done
# and, restarted after a failure (a crash, a lost node), resumes from the last
# checkpoint on the volume comap-training-runs: the run's directory,
# $COMAP_RUN, holds its checkpoint, model.pt, logs and curves. The rollout
# workers, comap-rollout, are a Deployment: scale it to the cores there are
# (they take the round's episodes and the policy from the learner; podman
# plays one replica). A fleet's planner on the same domain with --planner
# neural follows each new policy on train/policy.
apiVersion: v1
kind: ConfigMap
metadata:
  name: comap-training
data:
  COMAP_DOMAIN: "7"
  COMAP_RUN: "/var/lib/comap/runs/neural"
  COMAP_MIN_WORKERS: "1"          # live workers a round waits for
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: comap-training-config
data:
  config.yaml: |
    # The run's config, read when the run starts (a resumed run keeps its
    # own config.yaml); a key left out keeps its default (config/default.yaml:
    # the paper's PPO numbers, comap's nine training scenes).
    training:
      updates: 1000
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: comap-training-runs
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests: {storage: 1Gi}
---
apiVersion: v1
kind: Pod
metadata:
  name: comap-trainer
  labels: {app: comap, service: trainer}
spec:
  restartPolicy: OnFailure
  containers:
    - name: trainer
      image: comap:latest
      imagePullPolicy: IfNotPresent
      command: ["sh", "-c"]
      args:
        - |
          if [ -f "$COMAP_RUN/checkpoint.pt" ]; then
            exec comap-trainer --resume "$COMAP_RUN" --min-workers "$COMAP_MIN_WORKERS"
          else
            exec comap-trainer --out "$COMAP_RUN" --config /etc/comap/config.yaml --min-workers "$COMAP_MIN_WORKERS"
          fi
      envFrom:
        - configMapRef: {name: comap-training}
      livenessProbe:        # the learner's health instance on services/health
        exec: {command: [comap, status, --wait, "5", --expect, trainer]}
        initialDelaySeconds: 30
        periodSeconds: 30
        timeoutSeconds: 15
        failureThreshold: 3
      volumeMounts:
        - {name: config, mountPath: /etc/comap, readOnly: true}
        - {name: runs, mountPath: /var/lib/comap/runs}
  volumes:
    - name: config
      configMap: {name: comap-training-config}
    - name: runs
      persistentVolumeClaim: {claimName: comap-training-runs}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-rollout
  labels: {app: comap, service: rollout}
spec:
  replicas: 2
  selector:
    matchLabels: {app: comap, service: rollout}
  template:
    metadata:
      labels: {app: comap, service: rollout}
    spec:
      containers:
        - name: rollout
          image: comap:latest
          imagePullPolicy: IfNotPresent
          command: ["sh", "-c"]
          args:
            - exec comap-rollout --id "$HOSTNAME" --threads 1
          envFrom:
            - configMapRef: {name: comap-training}
          livenessProbe:    # the worker's health instance, named after its pod
            exec: {command: ["sh", "-c", "comap status --wait 5 --expect \"worker-$HOSTNAME\" > /dev/null"]}
            initialDelaySeconds: 30
            periodSeconds: 30
            timeoutSeconds: 15
            failureThreshold: 3
