# Where the shards go: /out/shard-I.ndjson, one file a completion index.
# ReadWriteMany, because the pods of one Job run at the same time on
# whichever nodes they land; the cluster's default StorageClass must offer
# it (NFS, CephFS, a cloud file store), or set storageClassName here.  With
# ReadWriteOnce only, keep parallelism at 1 or pin the pods to one node.
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: potholed-batch-out
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
