# potholed on Kubernetes: the base.  Render it with `kubectl kustomize
# deploy/base` (or an overlay, deploy/overlays/example); `make deploy-check`
# validates both offline (docs/operations.md).
---
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

labels:
  - pairs:
      app.kubernetes.io/name: potholed
      app.kubernetes.io/component: api
    includeSelectors: true

resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml

# The daemon's flags, as the POTHOLED_* variables it reads (docs/cli.md,
# "Options").  The generated name carries a hash of the contents, so a
# change of a setting rolls the pods.
configMapGenerator:
  - name: potholed-config
    envs:
      - potholed.env

images:
  - name: potholed
    newName: localhost/potholed
    newTag: latest
