# Bearer tokens for dogserve (docs/serving.md, Security). Add to an overlay:
#   components: [../../components/tokens]
# The Secret is NOT part of the repository; create it in the namespace first:
#   kubectl create secret generic dogserve-tokens \
#     --from-file=inference-tokens=./inference-tokens --from-file=admin-tokens=./admin-tokens
# (one token per line; '#' comments). Rotation: update the Secret, wait for the kubelet to
# refresh the mounted files (about a minute), then send SIGHUP or call DogAdmin.ReloadConfig on
# each pod: tokens are re-read without a restart.
# The native gRPC probes keep working: grpc.health.v1 is never token-checked.
apiVersion: kustomize.config.k8s.io/v1alpha1
kind: Component
patches:
  - target:
      kind: Deployment
      name: dogserve
    patch: |-
      - op: add
        path: /spec/template/spec/volumes/-
        value:
          name: tokens
          secret:
            secretName: dogserve-tokens
            defaultMode: 0440
      - op: add
        path: /spec/template/spec/containers/0/volumeMounts/-
        value:
          name: tokens
          mountPath: /run/secrets/dogserve/tokens
          readOnly: true
      - op: add
        path: /spec/template/spec/containers/0/args/-
        value: --inference-token-file=/run/secrets/dogserve/tokens/inference-tokens
      - op: add
        path: /spec/template/spec/containers/0/args/-
        value: --admin-token-file=/run/secrets/dogserve/tokens/admin-tokens
