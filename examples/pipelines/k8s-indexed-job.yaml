# A Kubernetes Indexed Job: 16 pods, each rendering its shard of the same batch.
#   kubectl apply -f examples/pipelines/k8s-indexed-job.yaml
# Kubernetes sets JOB_COMPLETION_INDEX (0 to completions - 1) in each pod; /data is a shared
# volume holding scenes.txt, the scenes, and the outputs. A failed pod is retried; the retry skips
# what its shard already wrote.
apiVersion: batch/v1
kind: Job
metadata:
  name: halfway-render
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: halfway
          image: halfway:latest   # a Debian image with mesa-vulkan-drivers (or a GPU driver) and the binary
          workingDir: /data
          command: ["/bin/sh", "-c"]
          args:
            - >-
              halfway render @scenes.txt -o 'out/{scene}/{view:03}.png' --views 36 --size 512x512
              --aov depth,normal --sidecar --shard "${JOB_COMPLETION_INDEX}/16"
              --log "logs/shard-${JOB_COMPLETION_INDEX}.jsonl"
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: halfway-data
