# The API port only.  The admin port (probes, /metrics) is not
# load-balanced: the kubelet and Prometheus address each pod itself.
---
apiVersion: v1
kind: Service
metadata:
  name: potholed
spec:
  type: ClusterIP
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
