models:
  - name: vgg
    versions: [1, 2]
    max-batch: 8
  - name: alex
    versions: all
    optional: true
model-defaults:
  sessions: 2
