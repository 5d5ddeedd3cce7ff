# A Kubernetes Indexed Job: 16 pods, each rendering its shard of the same batch.
#
# The image: examples/pipelines/Dockerfile (Debian with lavapipe and halfway's release binary),
# built from the repository's root and pushed where the cluster pulls from:
#   docker build -f examples/pipelines/Dockerfile -t REGISTRY/halfway:0.1.0 .
#   docker push REGISTRY/halfway:0.1.0
# then put that name in `image:` below and run
#   kubectl apply -f examples/pipelines/k8s-indexed-job.yaml
#
# Kubernetes sets JOB_COMPLETION_INDEX (0 to completions - 1) in each pod; /data is a shared
# volume holding scenes.txt and the scenes, where the outputs go (halfway creates out/ and logs/).
# A failed pod is retried; the retry skips what its shard already wrote.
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
          image: REGISTRY/halfway:0.1.0   # built by examples/pipelines/Dockerfile, as above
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
