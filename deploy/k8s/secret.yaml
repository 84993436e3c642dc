# The bearer token every RPC but health must carry. Replace the value before applying:
#   kubectl create secret generic muons-auth --from-literal=token="$(openssl rand -hex 32)"
apiVersion: v1
kind: Secret
metadata:
  name: muons-auth
type: Opaque
stringData:
  token: change-me
