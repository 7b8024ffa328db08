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
