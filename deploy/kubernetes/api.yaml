# unfold-server with UNFOLD_ROLE=api: serves the HTTP API on 8080 and enqueues jobs on Redis
# (redis.yaml); worker.yaml solves them. The Service `unfold-api` selects these pods only.
# UNFOLD_TOKEN comes from the Secret `unfold-token` (key `token`) when it exists:
#   kubectl create secret generic unfold-token --from-literal=token=...
apiVersion: v1
kind: Service
metadata:
  name: unfold-api
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: api
spec:
  selector:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: api
  ports:
    - name: http
      port: 8080
      targetPort: http
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: unfold-api
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: api
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: unfold
      app.kubernetes.io/component: api
  template:
    metadata:
      labels:
        app.kubernetes.io/name: unfold
        app.kubernetes.io/component: api
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      # Longer than UNFOLD_SHUTDOWN_GRACE_S: /readyz turns 503 at SIGTERM, requests in flight end.
      terminationGracePeriodSeconds: 30
      containers:
        - name: unfold
          image: unfold:latest  # the repository's Dockerfile; push it and name it here
          imagePullPolicy: IfNotPresent
          env:
            - name: UNFOLD_ROLE
              value: api
            - name: UNFOLD_REDIS_URL
              value: redis://redis:6379
            - name: UNFOLD_REDIS_PREFIX
              value: unfold
            - name: UNFOLD_REPLICA_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: UNFOLD_TOKEN
              valueFrom:
                secretKeyRef:
                  name: unfold-token
                  key: token
                  optional: true
            # Jobs are refused (413) here, before they are enqueued, when their memory estimate
            # exceeds this: keep it equal to the workers' (the default, half the node's memory,
            # ignores the container's limit).
            - name: UNFOLD_MAX_JOB_MEMORY_MB
              value: "3072"
            - name: UNFOLD_SHUTDOWN_GRACE_S
              value: "10"
          ports:
            - name: http
              containerPort: 8080
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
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
              cpu: 500m
              memory: 512Mi
            limits:
              # Uploads (--max-upload-mb, 64) are decoded and probed here before they are queued.
              memory: 2Gi
