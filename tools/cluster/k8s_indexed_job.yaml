# A campaign as a Kubernetes indexed Job (docs/CLUSTER.md): SHARDS pods, each given its 0-based
# JOB_COMPLETION_INDEX, all writing into one ReadWriteMany volume. Fill in the variables and
# apply:
#
#   PRESET=validation SHARDS=8 IMAGE=registry.example/dp-hil:latest CLAIM=hil-results \
#       envsubst < tools/cluster/k8s_indexed_job.yaml | kubectl apply -f -
#   kubectl wait --for=condition=complete --timeout=24h job/hil-$PRESET
#
# then the merge (one pod on the same volume, e.g. `kubectl run` with the image):
#   hil campaign --preset $PRESET --out /results/$PRESET --merge /results/$PRESET/shard-*-of-$SHARDS
#
# PRESET=capability runs the capability Level 3 rose (merge with
#   hil capability --level3 --out /results/capability --merge /results/capability/shard-*-of-$SHARDS).
#
# The image holds `hil` on its PATH and this repository's tools/ and data/ in /opt/dp-hil.
# parallelism = completions: a shard waiting for the others' results of an earlier stage needs
# them running at the same time.
apiVersion: batch/v1
kind: Job
metadata:
  name: hil-${PRESET}
spec:
  completionMode: Indexed
  completions: ${SHARDS}
  parallelism: ${SHARDS}
  backoffLimit: 4
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: ${IMAGE}
          workingDir: /opt/dp-hil
          command: ["tools/cluster/run_shard.sh", "${PRESET}", "${SHARDS}", "/results/${PRESET}"]
          env:
            - name: POLL_S
              value: "60"
          resources:
            requests: { cpu: "4", memory: 4Gi }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: ${CLAIM}
