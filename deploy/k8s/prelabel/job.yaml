apiVersion: batch/v1
kind: Job
metadata:
  name: dogserve-prelabel
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: prelabel
spec:
  completionMode: Indexed
  completions: 4        # shards; keep SHARDS below equal
  parallelism: 2
  backoffLimit: 8
  activeDeadlineSeconds: 86400
  ttlSecondsAfterFinished: 604800
  template:
    metadata:
      labels:
        app.kubernetes.io/name: dogserve
        app.kubernetes.io/component: prelabel
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: label
          image: dogserve:cpu   # any dogserve image: it carries dogctl
          command: ["/bin/sh", "/etc/dogserve-prelabel/label-shard.sh"]
          env:
            - name: SHARDS
              value: "4"
            - name: POD_NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
            # Every ready replica behind the headless Service, balanced round-robin by gRPC.
            - name: DOG_SERVER
              value: dns:///dogserve.$(POD_NAMESPACE).svc.cluster.local:50051
            - name: DATA
              value: /data
          resources:
            requests:
              cpu: 500m
              memory: 256Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: scripts
              mountPath: /etc/dogserve-prelabel
              readOnly: true
            - name: data
              mountPath: /data
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: scripts
          configMap:
            name: dogserve-prelabel
        - name: data
          persistentVolumeClaim:
            claimName: dogserve-recordings
        - name: tmp
          emptyDir: {}
