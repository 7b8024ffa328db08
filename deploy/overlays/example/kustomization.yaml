# An example overlay: the pavement system's namespace and registry, a
# dashboard origin for CORS, more room to scale, an ingress-nginx Ingress
# that keeps each vehicle on one pod, and the NetworkPolicy narrowed: the
# API port to that ingress controller, the admin port to Prometheus in the
# monitoring namespace.  Copy it and change what is yours.
---
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

namespace: pavement

resources:
  - ../../base
  - ingress.yaml

images:
  - name: localhost/potholed
    newName: registry.example.org/pavement/potholed
    newTag: "0.1.0"

configMapGenerator:
  - name: potholed-config
    behavior: merge
    literals:
      - POTHOLED_CORS_ORIGIN=https://dash.example.org

patches:
  - target:
      kind: HorizontalPodAutoscaler
      name: potholed
    patch: |-
      - op: replace
        path: /spec/maxReplicas
        value: 20
  # Admit the API port (rule 0 of the base) only from the ingress
  # controller's pods, and the admin port (rule 1) only from Prometheus's
  # (the labels of kube-prometheus-stack; the kubelet's probes come from
  # the node and are admitted regardless).
  - target:
      kind: NetworkPolicy
      name: potholed
    patch: |-
      - op: add
        path: /spec/ingress/0/from
        value:
          - namespaceSelector:
              matchLabels:
                kubernetes.io/metadata.name: ingress-nginx
            podSelector:
              matchLabels:
                app.kubernetes.io/name: ingress-nginx
      - op: add
        path: /spec/ingress/1/from
        value:
          - namespaceSelector:
              matchLabels:
                kubernetes.io/metadata.name: monitoring
            podSelector:
              matchLabels:
                app.kubernetes.io/name: prometheus
