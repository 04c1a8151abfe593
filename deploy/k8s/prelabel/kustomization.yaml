# Pre-labelling a set of recordings in parallel against the running dogserve replicas:
#   1. put the recordings on the volume claimed by dogserve-recordings (RWX), list them in
#      recordings.txt (one path per line, relative to the volume);
#   2. kubectl apply -k deploy/k8s/prelabel   (in the namespace of the dogserve Service)
# The Job is Indexed: pod i labels every line n with n % completions == i, so completions is the
# number of shards and parallelism how many run at once. Results: <volume>/labels/<recording>/.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: dogserve
resources:
  - job.yaml
configMapGenerator:
  - name: dogserve-prelabel
    files:
      - recordings.txt
      - label-shard.sh
