# The Fast DDS Discovery Server for a comap fleet whose pods' network has no
# multicast (many clusters), as a Service the participants find by name:
#   kubectl apply -f deploy/k8s/discovery-server.yaml -f deploy/k8s/comap.yaml
# with ROS_DISCOVERY_SERVER: "comap-discovery:11811" in the ConfigMap
# comap-fleet of comap.yaml (its commented line), so that every service is
# the server's client. Fast DDS resolves the name through the cluster's DNS.
# A robot's own process, or `comap status`, joins from outside the same way:
# ROS_DISCOVERY_SERVER at an address of the Service that it reaches (a
# NodePort, say), and ROS_SUPER_CLIENT=TRUE for `comap status` to see every
# participant instead of only those it shares topics with.
#
# Here: podman kube play starts the Deployment (it has no Services): give the
# pod an address with --ip and put that address in ROS_DISCOVERY_SERVER.
apiVersion: v1
kind: Service
metadata:
  name: comap-discovery
  labels: {app: comap, service: discovery}
spec:
  selector: {app: comap, service: discovery}
  ports:
    - {name: discovery, protocol: UDP, port: 11811, targetPort: 11811}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: comap-discovery
  labels: {app: comap, service: discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app: comap, service: discovery}
  template:
    metadata:
      labels: {app: comap, service: discovery}
    spec:
      containers:
        - name: discovery
          image: comap:latest
          imagePullPolicy: IfNotPresent
          # Server id 0 (the first address of ROS_DISCOVERY_SERVER), on every
          # address of the pod.
          command: [fast-discovery-server, -i, "0", -l, "0.0.0.0", -p, "11811"]
          ports:
            - {containerPort: 11811, protocol: UDP}
