apiVersion: apps/v1
kind: Deployment
metadata:
  name: muons-server
  labels: {app: muons-server}
spec:
  replicas: 2
  selector:
    matchLabels: {app: muons-server}
  template:
    metadata:
      labels: {app: muons-server}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
    spec:
      securityContext:
        runAsUser: 10001
        runAsNonRoot: true
        fsGroup: 10001
      terminationGracePeriodSeconds: 30
      containers:
        - name: server
          image: muons-server:latest
          imagePullPolicy: IfNotPresent
          args: ["--workers", "2", "--queue", "8", "--auth-token-file", "/secrets/token", "--shutdown-grace", "20"]
          env:
            - {name: MUONS_LISTEN, value: "0.0.0.0:50051"}
            - {name: MUONS_METRICS_LISTEN, value: "0.0.0.0:9464"}
            - {name: MUONS_DATA_DIR, value: /data}
            - {name: MUONS_LOG_FORMAT, value: json}
            - {name: MUONS_MAX_LOADED_POINTS, value: "40000000"}
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          # Native gRPC probes (grpc.health.v1, exempt from the token).
          readinessProbe:
            grpc: {port: 50051, service: muons.v1.PlanningService}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            initialDelaySeconds: 10
            periodSeconds: 10
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: maps, mountPath: /data}
            - {name: auth, mountPath: /secrets, readOnly: true}
      volumes:
        - name: maps
          persistentVolumeClaim: {claimName: muons-maps}
        - name: auth
          secret: {secretName: muons-auth}
