# KEDA (https://keda.sh) scales unfold-worker on the lag of the consumer group "workers" on the
# stream unfold:jobs (<UNFOLD_REDIS_PREFIX>:jobs): entries not yet delivered to any worker
# (XINFO GROUPS, Redis 7+). With UNFOLD_WORKERS=2 per pod, one more pod per 4 waiting jobs.
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: unfold-worker
  labels:
    app.kubernetes.io/name: unfold
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: unfold-worker
  minReplicaCount: 1
  maxReplicaCount: 20
  pollingInterval: 10
  # Scale down slowly: a pod that drains gives its running solves UNFOLD_SHUTDOWN_GRACE_S.
  cooldownPeriod: 300
  triggers:
    - type: redis-streams
      metadata:
        # The Service in redis.yaml by its full name (KEDA's operator runs in its own namespace):
        # change `default` to the namespace these manifests are applied in.
        address: redis.default.svc.cluster.local:6379
        stream: unfold:jobs
        consumerGroup: workers
        lagCount: "4"
