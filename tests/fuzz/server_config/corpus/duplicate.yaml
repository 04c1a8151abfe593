models:
  - name: a
  - name: a
