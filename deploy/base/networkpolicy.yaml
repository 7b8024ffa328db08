# Only the daemon's port is reachable, from anywhere in the cluster (an
# overlay narrows the sources, see deploy/overlays/example); nothing else
# on the pods is.  The pods open no connection themselves, so egress is
# closed entirely.  (The kubelet's probes come from the node, which common
# network plugins always admit.)
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: potholed
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: potholed
      app.kubernetes.io/component: api
  policyTypes: ["Ingress", "Egress"]
  ingress:
    - ports:
        - port: 8080
          protocol: TCP
  egress: []
