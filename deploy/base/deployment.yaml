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
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          envFrom:
            - configMapRef:
                name: potholed-config
          # Measured with deploy/measure.sh (docs/operations.md,
          # "Kubernetes"): the daemon with these settings peaked at 80 MiB
          # resident with its cache full (64 MiB, POTHOLED_CACHE_BYTES) and
          # 11 MiB idle; 256 open connections added 8 MiB.  The limit leaves
          # room for the connection limit (1024) and bodies being uploaded.
          # CPU: POTHOLED_THREADS=2 workers can use at most 2 cores; one core
          # requested is what the HPA's 70 % is measured against.
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 256Mi
          livenessProbe:
            httpGet:
              path: /livez
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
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
