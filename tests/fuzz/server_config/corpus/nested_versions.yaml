models:
  - {name: x, versions: [[1]]}
