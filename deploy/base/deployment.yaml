# The pods are stateless: each holds its own cache of decompositions, and
# any pod can answer any request that carries its vehicle (docs/operations.md,
# "Scaling out").
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: potholed
spec:
  replicas: 2
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # Longer than the preStop sleep (5 s) plus POTHOLED_DRAIN_SECONDS
      # (10 s) together, so the kubelet's SIGKILL never cuts a drain short.
      terminationGracePeriodSeconds: 25
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: potholed
              app.kubernetes.io/component: api
      containers:
        - name: potholed
          image: potholed
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          # http: the API, behind the Service.  admin: /livez, /readyz and
          # /metrics alone (POTHOLED_ADMIN_PORT), for the kubelet's probes
          # and Prometheus; not in the Service, so never load-balanced.
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: admin
              containerPort: 9090
              protocol: TCP
          envFrom:
            - configMapRef:
                name: potholed-config
          # Measured with deploy/measure.sh (docs/operations.md,
          # "Resources"): with these settings the daemon is 11 MiB idle and
          # peaked at 108 to 113 MiB resident with its cache full (64 MiB,
          # POTHOLED_CACHE_BYTES), within the request.  The limit is for the
          # worst-case estimate in potholed.env, about 243 MiB: the cache,
          # the answers and bodies pending (POTHOLED_MAX_PENDING_BYTES) plus
          # one computation of overshoot per worker, and the memory pools of
          # the connection limit (1024).
          # CPU: POTHOLED_WORKERS=2 compute threads can use at most 2 cores;
          # one core requested is what the HPA's 70 % is measured against.
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 256Mi
          # On the admin port: a flood on http (its compute queue full, its
          # connection limits reached) gets 503s on http, and neither
          # restarts the pod nor takes it out of the Service.
          livenessProbe:
            httpGet:
              path: /livez
              port: admin
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: admin
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          lifecycle:
            # Endpoints are removed while the pod still serves: the sleep
            # gives the Service and the ingress time to stop sending before
            # SIGTERM starts the drain (sleep is in the image: coreutils).
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            runAsNonRoot: true
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
