# motionsmith: stateless replicas behind one Service. Any replica serves any
# request: model ids are content hashes of the training input, and a model
# exported from one replica can be passed inline to another.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: motionsmith
  labels:
    app.kubernetes.io/name: motionsmith
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: motionsmith
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: motionsmith
    spec:
      # Must exceed MOTIONSMITH_SHUTDOWN_GRACE_SECS: on SIGTERM /readyz turns
      # 503 at once and in-flight requests get that long to finish.
      terminationGracePeriodSeconds: 40
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: motionsmith
      containers:
        - name: motionsmith
          # Built from the repository's Dockerfile; pin a tag or digest.
          image: motionsmith:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          env:
            - name: MOTIONSMITH_ADDR
              value: "0.0.0.0:8080"
            - name: MOTIONSMITH_LOG_FORMAT
              value: json
            - name: MOTIONSMITH_SHUTDOWN_GRACE_SECS
              value: "30"
            - name: MOTIONSMITH_REQUEST_TIMEOUT_SECS
              value: "60"
            # The model cache lives in each replica's memory: keep its byte
            # budget well under the memory limit below.
            - name: MOTIONSMITH_CACHE_MODELS
              value: "64"
            - name: MOTIONSMITH_CACHE_BYTES
              value: "268435456"
            - name: MOTIONSMITH_BODY_LIMIT
              value: "67108864"
            # The memory budget is 60% of this limit (requests in flight
            # plus the model cache); taken from the container's own limit
            # below, so the two cannot drift apart.
            - name: MOTIONSMITH_MEMORY_LIMIT
              valueFrom:
                resourceFieldRef:
                  containerName: motionsmith
                  resource: limits.memory
                  divisor: "1"
            # Optional bearer token for /v1/*: create the Secret first
            # (kubectl create secret generic motionsmith --from-literal=api-token=...).
            - name: MOTIONSMITH_API_TOKEN
              valueFrom:
                secretKeyRef:
                  name: motionsmith
                  key: api-token
                  optional: true
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 1
            failureThreshold: 30
          resources:
            requests:
              cpu: 500m
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 1536Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
