# Scale on CPU: every operation is CPU-bound work in a blocking thread, so
# CPU tracks load (memory does not: the model cache stays full by design).
# Scale up quickly, down slowly: a replica that goes away takes its model
# cache with it, and clients then pass the exported model inline.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: motionsmith
  labels:
    app.kubernetes.io/name: motionsmith
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: motionsmith
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Percent
          value: 100
          periodSeconds: 30
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
