# Maps live on shared storage (ReadWriteMany), so every replica serves the same maps: one
# upload through the Service reaches a replica, which writes the map file atomically
# (tmp -> fsync -> rename) where the others see it. Replicas load maps lazily on first use.
# See deploy/README.md for why this was chosen over per-replica copies.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: muons-maps
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
