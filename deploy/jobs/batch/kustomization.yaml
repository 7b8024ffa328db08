# potholed as a batch: one Indexed Job whose pods each answer one shard of
# an NDJSON file of request documents (`potholed compute --ndjson --shard
# I/N`), and write it to a volume a pipeline collects the shards from
# (docs/operations.md, "The batch Job").  Rendered on its own:
# `kubectl kustomize deploy/jobs/batch`; `make deploy-check` validates it
# and runs its shards with the binary.
---
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

# The base's name label; the component tells the batch's pods from the
# API's.  Not in selectors: the Job makes its own.
labels:
  - pairs:
      app.kubernetes.io/name: potholed
      app.kubernetes.io/component: batch
    includeSelectors: false
    includeTemplates: true

resources:
  - job.yaml
  - pvc.yaml

# The input, mounted at /in: one request document a line.  The name carries
# a hash of the contents, so a new input is a new pod template (delete the
# finished Job before applying it again; docs/operations.md).
configMapGenerator:
  - name: potholed-batch-input
    files:
      - lines.ndjson

images:
  - name: potholed
    newName: localhost/potholed
    newTag: latest
