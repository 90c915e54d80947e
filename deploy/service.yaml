# One ClusterIP Service in front of all replicas; no session affinity is
# needed because no request depends on which replica served the previous one.
apiVersion: v1
kind: Service
metadata:
  name: motionsmith
  labels:
    app.kubernetes.io/name: motionsmith
spec:
  type: ClusterIP
  sessionAffinity: None
  selector:
    app.kubernetes.io/name: motionsmith
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
