# An example overlay: the pavement system's namespace and registry, a
# dashboard origin for CORS, more room to scale, an ingress-nginx Ingress
# that keeps each vehicle on one pod, and the NetworkPolicy narrowed to
# that ingress controller.  Copy it and change what is yours.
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
  # Admit the daemon's port only from the ingress controller's pods.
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
