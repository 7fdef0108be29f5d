# A comap fleet on Kubernetes, or here with `podman kube play`:
#   podman kube play --network comap deploy/k8s/comap.yaml
#   podman kube down deploy/k8s/comap.yaml
#   kubectl apply -f deploy/k8s/comap.yaml
# One Deployment per service, every one from the image comap:latest
# (./dev image): the simulator, the mapping service and its hot standby, the
# global planner. The fleet's settings are the ConfigMap comap-fleet (the DDS
# domain by COMAP_DOMAIN, the scene, seed and planner), the services' config
# the ConfigMap comap-config (every key: config/default.yaml). Each pod is a
# DDS participant of its own on the pods' network, on the image's profile
# (lan.xml: UDP, multicast discovery, no shared memory). Where the pods'
# network has no multicast, run the Discovery Server (docs/deploy.md) and set
# ROS_DISCOVERY_SERVER in comap-fleet.
#
# Each container's liveness probe is `comap status --expect SERVICE`: live
# while the service's health instance (services/health) is seen on the
# domain, which is what a hung or partitioned service stops asserting.
#
# The commands go through sh so that the ConfigMap's values reach the
# arguments the same way under Kubernetes and podman (podman does not expand
# $(VAR) in args).
apiVersion: v1
kind: ConfigMap
metadata:
  name: comap-fleet
data:
  COMAP_DOMAIN: "7"
  COMAP_SCENE: "gibson-small:1"
  COMAP_SEED: "11"
  COMAP_PLANNER: "coscan"
  COMAP_SIM_MODE: "lockstep"      # or realtime
  # Where the pods' network has no multicast: deploy/k8s/discovery-server.yaml, and
  # ROS_DISCOVERY_SERVER: "comap-discovery:11811"
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: comap-config
data:
  config.yaml: |
    # The services' config; a key left out keeps its default (config/default.yaml).
    episode:
      robots: 3
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-sim
  labels: {app: comap, service: sim}
spec:
  replicas: 1
  selector:
    matchLabels: {app: comap, service: sim}
  template:
    metadata:
      labels: {app: comap, service: sim}
    spec:
      containers:
        - name: sim
          image: comap:latest
          imagePullPolicy: IfNotPresent
          livenessProbe:
            exec: {command: [comap, status, --wait, "5", --expect, sim]}
            initialDelaySeconds: 20
            periodSeconds: 30
            timeoutSeconds: 15
            failureThreshold: 3
          command: ["sh", "-c"]
          args:
            - exec comap-sim --config /etc/comap/config.yaml --scene "$COMAP_SCENE" --seed "$COMAP_SEED" --mode "$COMAP_SIM_MODE"
          envFrom:
            - configMapRef: {name: comap-fleet}
          volumeMounts:
            - {name: config, mountPath: /etc/comap, readOnly: true}
      volumes:
        - name: config
          configMap: {name: comap-config}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-mapping
  labels: {app: comap, service: mapping}
spec:
  replicas: 1
  selector:
    matchLabels: {app: comap, service: mapping}
  template:
    metadata:
      labels: {app: comap, service: mapping}
    spec:
      containers:
        - name: mapping
          image: comap:latest
          imagePullPolicy: IfNotPresent
          livenessProbe:
            exec: {command: [comap, status, --wait, "5", --expect, mapping]}
            initialDelaySeconds: 20
            periodSeconds: 30
            timeoutSeconds: 15
            failureThreshold: 3
          command: ["sh", "-c"]
          args:
            - exec comap-mapping --config /etc/comap/config.yaml --name mapping --strength 100
          envFrom:
            - configMapRef: {name: comap-fleet}
          volumeMounts:
            - {name: config, mountPath: /etc/comap, readOnly: true}
      volumes:
        - name: config
          configMap: {name: comap-config}
---
# The hot standby: integrates every frame as the primary does; readers follow
# the strongest live mapping service (exclusive ownership), so it takes over
# with nothing lost when the primary's pod goes.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-mapping-standby
  labels: {app: comap, service: mapping-standby}
spec:
  replicas: 1
  selector:
    matchLabels: {app: comap, service: mapping-standby}
  template:
    metadata:
      labels: {app: comap, service: mapping-standby}
    spec:
      containers:
        - name: mapping-standby
          image: comap:latest
          imagePullPolicy: IfNotPresent
          livenessProbe:
            exec: {command: [comap, status, --wait, "5", --expect, mapping-standby]}
            initialDelaySeconds: 20
            periodSeconds: 30
            timeoutSeconds: 15
            failureThreshold: 3
          command: ["sh", "-c"]
          args:
            - exec comap-mapping --config /etc/comap/config.yaml --name mapping-standby --strength 50
          envFrom:
            - configMapRef: {name: comap-fleet}
          volumeMounts:
            - {name: config, mountPath: /etc/comap, readOnly: true}
      volumes:
        - name: config
          configMap: {name: comap-config}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-planner
  labels: {app: comap, service: planner}
spec:
  replicas: 1
  selector:
    matchLabels: {app: comap, service: planner}
  template:
    metadata:
      labels: {app: comap, service: planner}
    spec:
      containers:
        - name: planner
          image: comap:latest
          imagePullPolicy: IfNotPresent
          livenessProbe:
            exec: {command: [comap, status, --wait, "5", --expect, planner]}
            initialDelaySeconds: 20
            periodSeconds: 30
            timeoutSeconds: 15
            failureThreshold: 3
          command: ["sh", "-c"]
          args:
            - exec comap-planner --config /etc/comap/config.yaml --planner "$COMAP_PLANNER" --seed "$COMAP_SEED"
          envFrom:
            - configMapRef: {name: comap-fleet}
          volumeMounts:
            - {name: config, mountPath: /etc/comap, readOnly: true}
      volumes:
        - name: config
          configMap: {name: comap-config}
