#!/usr/bin/env python3
"""GPU peer for bench/engine: PyTorch on the same card, same weights (the TorchScript export
written by make_fixtures.py --bench), same input, in its best configuration: fp16,
channels-last, cudnn.benchmark autotuning, and CUDA graphs; eager and fp32 are printed too.

Usage: torch_peer.py [--models bench-models] [--batches 1,16] [--iterations 200]
                     [--ours engine_bench.json] [--profile 12]
Prints one line per model x configuration x batch: milliseconds per batch and per frame. With
--ours (engine_bench's --benchmark_out JSON from the same card), also the ratio of PyTorch's
best device time to dogserve's device time (device/... rows) per model, batch and precision:
fp16 against PyTorch float16, tf32 and fp32 against PyTorch float32 (which may use TF32).
With --profile N, also the N kernels that take the most device time in one fp16 channels-last
eager pass per model and batch (torch.profiler), to set against engine_bench's node table.
"""
import argparse
import json
import os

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


def print_profile(name, batch, module, x, top):
    """The `top` kernels by device time of one eager pass (mean of five profiled passes)."""
    from torch.profiler import ProfilerActivity, profile
    passes = 5
    with torch.inference_mode():
        for _ in range(3):
            module(x)
        torch.cuda.synchronize()
        with profile(activities=[ProfilerActivity.CUDA]) as prof:
            for _ in range(passes):
                module(x)
            torch.cuda.synchronize()
    kernels = {}
    for e in prof.events():
        if e.device_type != torch.autograd.DeviceType.CUDA:
            continue
        us = e.time_range.elapsed_us()
        total, count = kernels.get(e.name, (0.0, 0))
        kernels[e.name] = (total + us, count + 1)
    whole = sum(t for t, _ in kernels.values()) / passes
    print(f"profile {name} b{batch} float16-cl eager: {whole / 1000:.3f} ms of kernels per pass")
    for kernel, (total, count) in sorted(kernels.items(), key=lambda kv: -kv[1][0])[:top]:
        print(f"  {total / passes / 1000:8.3f} ms  x{count // passes:<3d} {kernel[:110]}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--models", default="bench-models")
    p.add_argument("--batches", default="1,16")
    p.add_argument("--iterations", type=int, default=200)
    p.add_argument("--ours", help="engine_bench --benchmark_out JSON to compare with")
    p.add_argument("--profile", type=int, default=0, metavar="N",
                   help="print the N costliest kernels of a float16 channels-last pass")
    a = p.parse_args()
    best = {}  # (model, batch, "float16" | "float32") -> fastest PyTorch ms per batch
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
                    key = (name, batch, str(dtype).split(".")[-1])
                    best[key] = min(ms, best.get(key, float("inf")))
                if a.profile and dtype == torch.float16:
                    print_profile(name, batch, module, x, a.profile)
    if a.ours:
        print_ratios(a.ours, best)


def device_rows(path):
    """(model, batch, precision) -> ms of engine_bench's device/MODEL/bN/cuda-PREC rows."""
    with open(path, encoding="utf-8") as f:
        report = json.load(f)
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
    rows = {}
    for b in report.get("benchmarks", []):
        parts = b["name"].split("/")
        if len(parts) < 4 or parts[0] != "device" or not parts[3].startswith("cuda-"):
            continue
        rows[(parts[1], int(parts[2][1:]), parts[3][len("cuda-"):])] = (
            b["real_time"] * scale[b.get("time_unit", "ns")])
    return rows


def print_ratios(path, best):
    peer_dtype = {"fp16": "float16", "tf32": "float32", "fp32": "float32"}
    print("\nRatios (PyTorch best device time / dogserve device time; > 1: dogserve faster):")
    for (model, batch, precision), ours in sorted(device_rows(path).items()):
        theirs = best.get((model, batch, peer_dtype.get(precision, "")))
        if theirs is None:
            continue
        print(f"  {model:24s} b{batch:<3d} {precision:5s} vs torch {peer_dtype[precision]:8s} "
              f"{theirs / ours:6.2f}x  ({ours:.3f} ms vs {theirs:.3f} ms)")


if __name__ == "__main__":
    main()
