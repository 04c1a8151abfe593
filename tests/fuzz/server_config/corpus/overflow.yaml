model-defaults:
  max-batch: 99999999999999999999
