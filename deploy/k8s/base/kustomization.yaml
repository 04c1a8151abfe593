# dogserve on Kubernetes: the parts every deployment shares. Apply an overlay, not this base:
#   kubectl apply -k deploy/k8s/overlays/cpu     (or overlays/gpu)
# The ServiceMonitor needs the prometheus-operator CRDs; the HPA needs a custom-metrics API
# (e.g. prometheus-adapter with deploy/k8s/prometheus-adapter-rules.yaml).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - pdb.yaml
  - hpa.yaml
  - servicemonitor.yaml
# The server configuration (a copy of configs/dogserve.yaml, kept identical by a test). The
# generated name carries a content hash, so a changed config rolls the Deployment.
configMapGenerator:
  - name: dogserve-config
    files:
      - dogserve.yaml
