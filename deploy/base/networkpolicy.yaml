# Only the daemon's two ports are reachable; nothing else on the pods is.
#   - http (8080), the API: from anywhere in the cluster (an overlay narrows
#     the sources, see deploy/overlays/example).
#   - admin (9090), /livez, /readyz and /metrics: for Prometheus, which
#     scrapes it.  An overlay should narrow it to the monitoring namespace
#     (the example overlay does).  The kubelet's probes come from the node,
#     which common network plugins always admit, whatever the rules.
# One rule per port, so that an overlay narrows each on its own.  The pods
# open no connection themselves, so egress is closed entirely.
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
    - ports:
        - port: 9090
          protocol: TCP
  egress: []
