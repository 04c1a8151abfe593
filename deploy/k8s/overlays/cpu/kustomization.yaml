# dogserve on CPU nodes: kubectl apply -k deploy/k8s/overlays/cpu
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
labels:
  - pairs:
      app.kubernetes.io/part-of: dogserve
      dogserve.dev/variant: cpu
images:
  - name: dogserve
    newName: dogserve
    newTag: cpu    # docker build -f docker/Dockerfile.cpu -t dogserve:cpu .
patches:
  - path: resources.yaml
