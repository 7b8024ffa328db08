# Scales on CPU: a request's cost is CPU time (docs/operations.md: the CPU
# per request of each kind of request), and a pod's memory is bounded by its
# cache.
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: potholed
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: potholed
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      # A new pod starts with an empty cache: do not drop pods on a dip.
      stabilizationWindowSeconds: 300
