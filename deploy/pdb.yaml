# Keep at least one replica serving during node drains and upgrades.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: motionsmith
  labels:
    app.kubernetes.io/name: motionsmith
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: motionsmith
