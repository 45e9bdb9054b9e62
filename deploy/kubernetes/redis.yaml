# Redis for the unfold job stream (unfold:jobs, consumer group "workers"): one StatefulSet pod with
# a PersistentVolumeClaim for /data, append-only file fsynced every second, and noeviction (a full
# Redis refuses writes, so new jobs are refused, instead of silently evicting queued ones).
# `redis` is the address clients use; `redis-headless` gives the StatefulSet its pod DNS names.
apiVersion: v1
kind: Service
metadata:
  name: redis
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: redis
spec:
  selector:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: redis
  ports:
    - name: redis
      port: 6379
      targetPort: redis
---
apiVersion: v1
kind: Service
metadata:
  name: redis-headless
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: redis
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: redis
  ports:
    - name: redis
      port: 6379
      targetPort: redis
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: redis
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: redis
spec:
  serviceName: redis-headless
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: unfold
      app.kubernetes.io/component: redis
  template:
    metadata:
      labels:
        app.kubernetes.io/name: unfold
        app.kubernetes.io/component: redis
    spec:
      securityContext:
        fsGroup: 999  # the redis user of the redis:7 image, so it can write the volume
      terminationGracePeriodSeconds: 30
      containers:
        - name: redis
          image: redis:7
          args:
            - --appendonly
            - "yes"
            - --appendfsync
            - everysec
            - --maxmemory-policy
            - noeviction
            # Below the container's memory limit, so Redis refuses writes before it is OOM-killed.
            - --maxmemory
            - 1536mb
          ports:
            - name: redis
              containerPort: 6379
          volumeMounts:
            - name: data
              mountPath: /data
          readinessProbe:
            exec:
              command: ["redis-cli", "ping"]
            periodSeconds: 5
            timeoutSeconds: 3
          livenessProbe:
            exec:
              command: ["redis-cli", "ping"]
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
          resources:
            requests:
              cpu: 250m
              memory: 512Mi
            limits:
              memory: 2Gi
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
