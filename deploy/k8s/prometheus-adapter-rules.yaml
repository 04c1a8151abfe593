# prometheus-adapter rule (Helm values key `rules.custom`) that serves dog_queue_depth as the
# Pods custom metric the HPA in base/hpa.yaml scales on. Not a Kubernetes resource; not part of
# any kustomization.
rules:
  custom:
    - seriesQuery: 'dog_queue_depth{namespace!="",pod!=""}'
      resources:
        overrides:
          namespace: {resource: namespace}
          pod: {resource: pod}
      name:
        matches: "^dog_queue_depth$"
        as: "dog_queue_depth"
      metricsQuery: 'max by (<<.GroupBy>>) (<<.Series>>{<<.LabelMatchers>>})'
