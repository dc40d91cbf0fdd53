# A fault campaign (tools/campaign) fanned out as a Kubernetes Indexed Job: one pod per
# shard, the pod's JOB_COMPLETION_INDEX (0..completions-1) mapped to --shard INDEX+1/SHARDS.
# Each pod runs its shard in one tools/canvm boot (QEMU TCG, no privileges, no CAN on the
# node needed) and writes its --out folder (campaign.json, junit.xml, run-NNN/ with each
# run's artefacts and junit.xml) to the shared volume; when the Job is complete,
#   tools/campaign merge /results/shard-*  --out /results/merged
# joins them (the report equals the unsharded campaign's). The same seed and SHARDS give
# the same runs on any cluster. Apply with
#   kubectl apply -f tools/k8s/campaign-job.yaml
# after setting the image (a build of this repository on Debian 12 with tools/install-deps
# run and build/ built) and the volume. tools/tests/campaign_shard_test.py checks that this
# file parses and that each index selects its shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: rig-campaign
spec:
  completionMode: Indexed
  completions: 4        # = SHARDS below
  parallelism: 4
  backoffLimit: 4       # a failed shard's pod is retried: it draws the same runs again
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: campaign
          image: registry.example.org/rig:latest   # this repository, built
          workingDir: /rig
          env:
            - name: SHARDS
              value: "4"
            - name: RUNS
              value: "100"
            - name: SEED
              value: "300"
            - name: CAMPAIGN_ARGS   # more tools/campaign options, e.g. "--auth --jobs 2"
              value: "--jobs 2"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec tools/campaign --no-build
              --shard "$((JOB_COMPLETION_INDEX + 1))/$SHARDS"
              --runs "$RUNS" --seed "$SEED"
              --out "/results/shard-$((JOB_COMPLETION_INDEX + 1))"
              $CAMPAIGN_ARGS
          resources:
            requests:
              cpu: "2"
              memory: 3Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: rig-campaign-results
