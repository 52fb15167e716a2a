# kubectl apply -k docker/k8s   (after writing the token file: see docker/README.md, "Kubernetes")
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: heredity
resources:
  - namespace.yaml
  - workers-service.yaml
  - worker-deployment.yaml
  - network-policy.yaml
  - data-pvc.yaml
  - master-job.yaml
# The shared token, from a file that is never committed (docker/k8s/.gitignore):
#   (umask 077 && head -c 32 /dev/urandom | base64 > docker/k8s/token)
secretGenerator:
  - name: heredity-token
    files:
      - token
    options:
      disableNameSuffixHash: true
images:
  - name: heredity-worker
    newTag: latest
  - name: heredity-master
    newTag: latest
