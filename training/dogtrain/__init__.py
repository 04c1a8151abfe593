"""dogtrain: training, evaluation and ONNX export of the dogserve FCNs (thesis chapters 3-5)."""
