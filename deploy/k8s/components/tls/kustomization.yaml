# TLS on dogserve's gRPC port (docs/serving.md, Security). Add to an overlay:
#   components: [../../components/tls]
# The Secret is NOT part of the repository (cert-manager or by hand), type kubernetes.io/tls plus
# the CA that signed the server certificate (used by the probes):
#   kubectl create secret generic dogserve-tls --type=kubernetes.io/tls \
#     --from-file=tls.crt=server.crt --from-file=tls.key=server.key --from-file=ca.crt=ca.crt
# The certificate must name the Service (dogserve.NAMESPACE.svc.cluster.local; clients of the
# headless Service use that name). Certificates are read at start: roll the pods after renewal
# (kubectl rollout restart deploy/dogserve).
#
# Kubernetes' native gRPC probes cannot speak TLS, so this component replaces them with exec
# probes running the image's dogserve-healthcheck (grpc.health.v1 over TLS to 127.0.0.1, the
# certificate checked against DOG_HEALTH_TLS_SERVER_NAME). Health needs no token.
#
# mTLS (tls-client-ca) on top: add the client CA to the Secret as client-ca.crt, a probe client
# certificate as probe.crt / probe.key, and in the overlay:
#   - op: add
#     path: /spec/template/spec/containers/0/args/-
#     value: --tls-client-ca=/run/secrets/dogserve/tls/client-ca.crt
#   - op: add
#     path: /spec/template/spec/containers/0/env/-
#     value: {name: DOG_HEALTH_TLS_CERT, value: /run/secrets/dogserve/tls/probe.crt}
#   - op: add
#     path: /spec/template/spec/containers/0/env/-
#     value: {name: DOG_HEALTH_TLS_KEY, value: /run/secrets/dogserve/tls/probe.key}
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
          name: tls
          secret:
            secretName: dogserve-tls
            defaultMode: 0440
      - op: add
        path: /spec/template/spec/containers/0/volumeMounts/-
        value:
          name: tls
          mountPath: /run/secrets/dogserve/tls
          readOnly: true
      - op: add
        path: /spec/template/spec/containers/0/args/-
        value: --tls-cert=/run/secrets/dogserve/tls/tls.crt
      - op: add
        path: /spec/template/spec/containers/0/args/-
        value: --tls-key=/run/secrets/dogserve/tls/tls.key
      - op: add
        path: /spec/template/spec/containers/0/env
        value:
          - name: DOG_HEALTH_TLS_CA
            value: /run/secrets/dogserve/tls/ca.crt
          - name: DOG_HEALTH_TLS_SERVER_NAME
            value: dogserve
          - name: DOG_HEALTH_TIMEOUT_S
            value: "2"
      - op: replace
        path: /spec/template/spec/containers/0/startupProbe
        value:
          exec:
            command: ["/usr/local/bin/dogserve-healthcheck", "127.0.0.1:50051", "dog.v1.DogInference"]
          periodSeconds: 2
          timeoutSeconds: 3
          failureThreshold: 60
      - op: replace
        path: /spec/template/spec/containers/0/readinessProbe
        value:
          exec:
            command: ["/usr/local/bin/dogserve-healthcheck", "127.0.0.1:50051", "dog.v1.DogInference"]
          periodSeconds: 5
          timeoutSeconds: 3
          failureThreshold: 2
      - op: replace
        path: /spec/template/spec/containers/0/livenessProbe
        value:
          exec:
            command: ["/usr/local/bin/dogserve-healthcheck", "127.0.0.1:50051", ""]
          periodSeconds: 10
          timeoutSeconds: 3
          failureThreshold: 3
