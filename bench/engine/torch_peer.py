#!/usr/bin/env python3
"""GPU peer for bench/engine: PyTorch on the same card, same weights (the TorchScript export
written by make_fixtures.py --bench), same input, in its best configuration: fp16,
channels-last, cudnn.benchmark autotuning, and CUDA graphs; eager and fp32 are printed too.

Usage: torch_peer.py [--models bench-models] [--batches 1,16] [--iterations 200]
Prints one line per model x configuration x batch: milliseconds per batch and per frame.
"""
import argparse
import os
import time

import torch


def timed(fn, iterations):
    for _ in range(10):
        fn()
    torch.cuda.synchronize()
    start = torch.cuda.Event(enable_timing=True)
    end = torch.cuda.Event(enable_timing=True)
    start.record()
    for _ in range(iterations):
        fn()
    end.record()
    torch.cuda.synchronize()
    return start.elapsed_time(end) / iterations


def run(module, x, graphs, iterations):
    with torch.inference_mode():
        if not graphs:
            return timed(lambda: module(x), iterations)
        static_x = x.clone()
        stream = torch.cuda.Stream()
        stream.wait_stream(torch.cuda.current_stream())
        with torch.cuda.stream(stream):
            for _ in range(3):
                module(static_x)
        torch.cuda.current_stream().wait_stream(stream)
        graph = torch.cuda.CUDAGraph()
        with torch.cuda.graph(graph):
            module(static_x)
        return timed(graph.replay, iterations)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--models", default="bench-models")
    p.add_argument("--batches", default="1,16")
    p.add_argument("--iterations", type=int, default=200)
    a = p.parse_args()
    torch.backends.cudnn.benchmark = True
    print(f"device {torch.cuda.get_device_name()}, torch {torch.__version__}, "
          f"cudnn {torch.backends.cudnn.version()}")
    for name in sorted(os.listdir(a.models)):
        path = os.path.join(a.models, name, "model.pt")
        if not os.path.exists(path):
            continue
        import onnx  # only for the input shape
        dims = onnx.load(os.path.join(a.models, name, "model.onnx")).graph.input[0]
        shape = [d.dim_value for d in dims.type.tensor_type.shape.dim][1:]
        for batch in [int(b) for b in a.batches.split(",")]:
            for dtype, cl in ((torch.float16, True), (torch.float32, False)):
                module = torch.jit.load(path, map_location="cuda").eval().to(dtype)
                fmt = torch.channels_last if cl else torch.contiguous_format
                module = module.to(memory_format=fmt)
                x = torch.rand(batch, *shape, device="cuda", dtype=dtype).to(memory_format=fmt)
                for graphs in (False, True):
                    ms = run(module, x, graphs, a.iterations)
                    tag = f"{str(dtype).split('.')[-1]}{'-cl' if cl else ''}{'-graphs' if graphs else '-eager'}"
                    print(f"torch  {name:24s} b{batch:<3d} {tag:22s} {ms:8.3f} ms/batch "
                          f"{ms / batch:8.3f} ms/frame")


if __name__ == "__main__":
    main()
