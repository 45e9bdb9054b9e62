# unfold-server with UNFOLD_ROLE=worker: reads jobs from the stream unfold:jobs as a consumer of the
# group "workers", solves UNFOLD_WORKERS of them at a time, and serves only /healthz, /readyz
# (503 while Redis is unreachable or the pod drains) and /metrics on 8080; no Service selects it.
# keda.yaml scales it on the group's lag.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: unfold-worker
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: worker
spec:
  replicas: 2  # KEDA (keda.yaml) takes over when installed
  selector:
    matchLabels:
      app.kubernetes.io/name: unfold
      app.kubernetes.io/component: worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: unfold
        app.kubernetes.io/component: worker
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      # Longer than UNFOLD_SHUTDOWN_GRACE_S (60): at SIGTERM running solves get the grace period,
      # then the server cancels what is left and exits before the kubelet's SIGKILL. A job cut
      # short is claimed again by another worker after UNFOLD_CLAIM_TIMEOUT_S.
      terminationGracePeriodSeconds: 90
      containers:
        - name: unfold
          image: unfold:latest  # the repository's Dockerfile; push it and name it here
          imagePullPolicy: IfNotPresent
          env:
            - name: UNFOLD_ROLE
              value: worker
            - name: UNFOLD_REDIS_URL
              value: redis://redis:6379
            - name: UNFOLD_REDIS_PREFIX
              value: unfold
            - name: UNFOLD_REPLICA_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: UNFOLD_WORKERS
              value: "2"
            # Two solves at 3 GiB each fit the 8 GiB limit below.
            - name: UNFOLD_MAX_JOB_MEMORY_MB
              value: "3072"
            - name: UNFOLD_CLAIM_TIMEOUT_S
              value: "30"
            - name: UNFOLD_MAX_ATTEMPTS
              value: "3"
            - name: UNFOLD_SHUTDOWN_GRACE_S
              value: "60"
          ports:
            - name: http
              containerPort: 8080
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              memory: 8Gi
