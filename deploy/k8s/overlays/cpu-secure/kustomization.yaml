# dogserve on CPU nodes with TLS and bearer tokens: kubectl apply -k deploy/k8s/overlays/cpu-secure
# Create the Secrets dogserve-tls and dogserve-tokens first (see the components); none is
# committed here. The server certificate must be valid for the name "dogserve" (the probes'
# DOG_HEALTH_TLS_SERVER_NAME) and for dogserve.NAMESPACE.svc.cluster.local (the clients).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../cpu
components:
  - ../../components/tls
  - ../../components/tokens
