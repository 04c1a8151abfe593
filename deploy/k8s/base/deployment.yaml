apiVersion: apps/v1
kind: Deployment
metadata:
  name: dogserve
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: dogserve
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: dogserve
        app.kubernetes.io/component: server
    spec:
      # preStop sleep (5 s: endpoints and clients' DNS see the pod go) + shutdown-grace-s (1 s:
      # NOT_SERVING, health-watching clients move away) + drain-timeout-s (10 s in dogserve.yaml)
      # + 5 s margin. Keep in step with the two settings; a test checks it.
      terminationGracePeriodSeconds: 21
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: dogserve
              app.kubernetes.io/component: server
      containers:
        - name: dogserve
          image: dogserve
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/dogserve/dogserve.yaml"]
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          # Native gRPC probes (grpc.health.v1). Readiness asks for the inference service, which
          # goes NOT_SERVING as soon as SIGTERM arrives; liveness asks for the server as a whole.
          startupProbe:
            grpc:
              port: 50051
              service: dog.v1.DogInference
            periodSeconds: 2
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
              service: dog.v1.DogInference
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
              service: ""
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          resources:
            requests:
              cpu: "2"
              memory: 896Mi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/dogserve
              readOnly: true
            # Extra models (issue: model registry) go here, read-only; the image ships its own
            # in /usr/local/share/dogserve/models. Replace the emptyDir with a PVC or an image
            # volume in an overlay.
            - name: models
              mountPath: /var/lib/dogserve/models
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: config
          configMap:
            name: dogserve-config
        - name: models
          emptyDir: {}
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
