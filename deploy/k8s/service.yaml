apiVersion: v1
kind: Service
metadata:
  name: muons-server
spec:
  selector: {app: muons-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
