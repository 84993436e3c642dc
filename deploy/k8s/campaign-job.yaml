# A campaign as N shards (an Indexed Job): shard i runs the trials whose index % N == i against
# the Service and writes its own results file on the shared volume. Merge when all are done:
#   kubectl run muons-merge --rm -it --image=muons-sim:latest --overrides='...mount muons-results...' -- \
#     sh -c 'muons-sim merge /results/paper-*.csv --out /results/paper.csv && \
#            python3 /usr/local/bin/muons-report /results/paper.csv --out /results/report'
apiVersion: batch/v1
kind: Job
metadata:
  name: muons-campaign
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16   # a restarted shard resumes its results file
  template:
    spec:
      restartPolicy: OnFailure
      securityContext: {runAsUser: 10001, fsGroup: 10001}
      containers:
        - name: campaign
          image: muons-sim:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec muons-sim campaign /usr/share/muons/campaigns/paper.json
              --server muons-server:50051 --token "$(cat /secrets/token)" --jobs 2
              --shard "${JOB_COMPLETION_INDEX}/8" --results "/results/paper-${JOB_COMPLETION_INDEX}.csv"
              --cache-dir /results/cache-${JOB_COMPLETION_INDEX}
          resources:
            requests: {cpu: "2", memory: 3Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
            - {name: auth, mountPath: /secrets, readOnly: true}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: muons-results}
        - name: auth
          secret: {secretName: muons-auth}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: muons-results
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 5Gi
