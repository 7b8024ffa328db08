# ingress-nginx in front of the pods.  upstream-hash-by sends every request
# with the same X-Vehicle-Id header to the same pod (consistent hashing),
# so that pod's cache holds the vehicle; the daemon itself ignores the
# header (docs/operations.md, "Scaling out").
---
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: potholed
  annotations:
    nginx.ingress.kubernetes.io/upstream-hash-by: "$http_x_vehicle_id"
    # A full vehicle document can be up to POTHOLED_MAX_BODY_BYTES (1 MiB).
    nginx.ingress.kubernetes.io/proxy-body-size: "1m"
spec:
  ingressClassName: nginx
  rules:
    - host: potholed.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: potholed
                port:
                  name: http
