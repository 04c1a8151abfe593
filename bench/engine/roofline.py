#!/usr/bin/python3
"""Work of an FCN export, for roofline estimates (docs/performance.md).

Usage: roofline.py MODEL.onnx... [--batch 1] [--bytes-per-value 2]
Prints per model: the multiply-accumulates of its Conv and ConvTranspose nodes and the bytes of
activations its nodes write, at the declared input size and the given batch. Floors follow as
2 x MAC / peak FLOP/s and (bytes written + bytes read, about twice the written) / bandwidth.
"""
import argparse

import onnx
from onnx import numpy_helper, shape_inference


def work(path, batch):
    model = onnx.load(path)
    model.graph.input[0].type.tensor_type.shape.dim[0].dim_value = batch
    model = shape_inference.infer_shapes(model)
    graph = model.graph
    shapes = {v.name: [d.dim_value for d in v.type.tensor_type.shape.dim]
              for v in list(graph.value_info) + list(graph.output) + list(graph.input)}
    weights = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    macs = values = 0
    for node in graph.node:
        out = shapes.get(node.output[0])
        if out:
            count = 1
            for d in out:
                count *= d
            values += count
        if node.op_type == "Conv":
            w = weights[node.input[1]]
            macs += (w.size // w.shape[0]) * out[0] * out[1] * out[2] * out[3]
        elif node.op_type == "ConvTranspose":
            x = shapes[node.input[0]]
            macs += weights[node.input[1]].size * x[0] * x[2] * x[3]
    return shapes[graph.input[0].name], macs, values


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("models", nargs="+")
    p.add_argument("--batch", type=int, default=1)
    p.add_argument("--bytes-per-value", type=float, default=2.0, help="2: fp16, 4: fp32")
    a = p.parse_args()
    for path in a.models:
        shape, macs, values = work(path, a.batch)
        print(f"{path}: input {shape}, {macs / 1e9:.2f} GMAC = {2 * macs / 1e9:.1f} GFLOP, "
              f"activations written {values * a.bytes_per_value / 1e6:.0f} MB")


if __name__ == "__main__":
    main()
