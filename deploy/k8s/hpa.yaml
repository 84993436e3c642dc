# Plans are CPU-bound: scale on CPU.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: muons-server
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: muons-server}
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
