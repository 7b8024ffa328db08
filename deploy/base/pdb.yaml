# A voluntary disruption (a node drain) takes at most one pod at a time.
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: potholed
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: potholed
      app.kubernetes.io/component: api
