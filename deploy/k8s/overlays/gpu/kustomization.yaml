# dogserve on GPU nodes (NVIDIA device plugin): kubectl apply -k deploy/k8s/overlays/gpu
# One dogserve fills one GPU; scale out with replicas, not with more GPUs per pod.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
labels:
  - pairs:
      app.kubernetes.io/part-of: dogserve
      dogserve.dev/variant: gpu
images:
  - name: dogserve
    newName: dogserve
    newTag: cuda   # docker build -f docker/Dockerfile.cuda -t dogserve:cuda .
patches:
  - path: gpu.yaml
  - target:
      kind: HorizontalPodAutoscaler
      name: dogserve
    patch: |-
      - op: replace
        path: /spec/minReplicas
        value: 1
      - op: replace
        path: /spec/maxReplicas
        value: 4
  - target:
      kind: PodDisruptionBudget
      name: dogserve
    patch: |-
      - op: replace
        path: /spec/maxUnavailable
        value: 1
