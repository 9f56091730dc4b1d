# kubectl apply -k deploy/k8s   (after replacing the placeholders in
# secrets.yaml, or dropping it and creating the two Secrets yourself)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: vantage
resources:
  - secrets.yaml
  - pvc.yaml
  - deployment.yaml
  - service.yaml
  - pdb.yaml
  - networkpolicy.yaml
images:
  # The image the Dockerfile builds (docker build -t vantage:dev .); point
  # newName/newTag at your registry's copy.
  - name: vantage:dev
