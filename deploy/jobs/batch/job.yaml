# One pod a completion index, each answering one shard of /in/lines.ndjson:
# the lines whose 0-based index mod 4 is the pod's index, one answer a line
# with "line" (the input line's number) first, so that the shards merge
# back into input order by sorting on it (docs/operations.md, "The batch
# Job").  completions is N, and the 4 of --shard must be the same number.
---
apiVersion: batch/v1
kind: Job
metadata:
  name: potholed-batch
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  # An index whose pod fails is retried on its own, twice; the other
  # indexes go on, and their shards are kept.
  backoffLimitPerIndex: 2
  # The whole batch, retries included.  Size it to the input: a line costs
  # 0.03 to 2.5 ms of CPU for the usual documents, at most what
  # POTHOLED_MAX_WORK admits (docs/operations.md, "Capacity").
  activeDeadlineSeconds: 3600
  # Long enough to collect the shards' logs; the shards themselves stay on
  # the volume.
  ttlSecondsAfterFinished: 86400
  # potholed compute exits 0 (every line a result), 3 (some lines are
  # problem documents: answers, in the shard), 2 (usage error) or 1 (I/O
  # or internal failure).  The container's shell turns 3 into 0, so those
  # pods succeed: a pod failure policy cannot do it (its Ignore would run
  # the index again and again, until activeDeadlineSeconds).  2 is the
  # same on every index: fail the Job at once.  1 is retried, within
  # backoffLimitPerIndex.  A pod evicted or preempted is not counted.
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: potholed
          operator: In
          values: [2]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
            status: "True"
  template:
    spec:
      # Required by a pod failure policy: a failed pod is replaced, not
      # restarted in place.
      restartPolicy: Never
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The volume's files belong to the pods' group, so that uid 10001
        # can write the shards.
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: potholed
          image: potholed
          imagePullPolicy: IfNotPresent
          # The image's /bin/sh (dash, of debian:bookworm-slim) runs potholed
          # (args, the image's entrypoint first) with its output in
          # /out/shard-I.ndjson, written as .part and renamed once
          # complete, and turns exit 3 into 0.  No $(...) here: the kubelet
          # would expand it.
          command:
            - /bin/sh
            - -c
            - |
              i=${JOB_COMPLETION_INDEX:?not an Indexed Job pod}
              out=/out/shard-$i.ndjson
              : >"$out.part" || exit 1
              "$@" >"$out.part"
              status=$?
              case $status in
                0) ;;
                3) echo "shard $i: some lines are problem documents" \
                     "(exit 3), answered in $out" >&2 ;;
                *) exit $status ;;
              esac
              mv "$out.part" "$out" || exit 1
            - potholed-shard
          args:
            - /usr/local/bin/potholed
            - compute
            - --ndjson
            - --shard
            - $(JOB_COMPLETION_INDEX)/4
            - /in/lines.ndjson
          # One process computing one line at a time: one core.  Memory:
          # the batch's cache of decompositions (--cache-bytes, 64 MiB by
          # default), one computation (36 MiB at its peak at the default
          # limits) and the process (11 MiB), about 111 MiB, within the
          # request (docs/operations.md, "Resources").
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 256Mi
          volumeMounts:
            - name: input
              mountPath: /in
              readOnly: true
            - name: shards
              mountPath: /out
          securityContext:
            runAsNonRoot: true
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: input
          configMap:
            name: potholed-batch-input
        - name: shards
          persistentVolumeClaim:
            claimName: potholed-batch-out
