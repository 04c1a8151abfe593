#!/usr/bin/python3
"""Multi-GPU scaling benchmark of dogserve (docs/performance.md, "Scaling across GPUs").

For each N in --gpus (default 1,2,4,8, capped at the devices the machine has), starts one
dogserve that places --model on devices 0..N-1 (`--model-defaults.devices`, --sessions per
device), drives it with `dogctl bench` at --per-gpu-concurrency x N requests outstanding
(closed loop, Segment, UINT8 planes), and prints throughput, p50 and p99 per N with the scaling
efficiency throughput(N) / (N x throughput(1)). The issue's target is an efficiency >= 0.9;
exit status 1 when a point misses --min-efficiency (default 0.9), 2 when a run failed.

  scripts/gpu_scaling.py                                  # shipped VGG, 600 x 600, every GPU
  scripts/gpu_scaling.py --gpus 1,2 --json scaling.json
  scripts/gpu_scaling.py --backend cpu --gpus 1 --models-dir DIR --model M --generate 60x90
      # the script itself, without a GPU (the cpu backend has one device)

The load generator runs on the same host; with many GPUs it needs the cores to keep them busy
(the report prints the client's CPU time so that a client-bound point can be told apart).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dogload  # noqa: E402


def visible_gpus():
    """Number of CUDA devices nvidia-smi lists (0 without a driver)."""
    try:
        out = subprocess.run(["nvidia-smi", "-L"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return 0
    return sum(1 for line in out.stdout.splitlines() if line.startswith("GPU "))


def run_point(args, n, dogserve, dogctl, work):
    devices = ",".join(str(d) for d in range(n))
    server_args = ["--models-dir", args.models_dir, "--model-scan", "false",
                   "--backend", args.backend, "--default-model", args.model,
                   "--model-defaults.devices", devices,
                   "--model-defaults.sessions", str(args.sessions),
                   "--model-defaults.max-batch", str(args.max_batch),
                   "--model-defaults.max-queue-delay-us", str(args.max_queue_delay_us),
                   "--model-defaults.queue-size", str(max(64, 4 * args.per_gpu_concurrency * n)),
                   "--workers", str(args.workers), "--config", write_config(work, args.model)]
    if args.precision:
        server_args += ["--model-defaults.precision", args.precision]
    server = dogload.Server(dogserve, server_args).start(timeout_s=600)
    report_path = os.path.join(work, f"bench_{n}.json")
    concurrency = args.per_gpu_concurrency * n
    cmd = [dogctl, "bench", "--server", server.address, "--task", "segment", "--model",
           args.model, "--concurrency", str(concurrency), "--generate", args.generate,
           "--plane-dtype", "uint8",
           "--warmup-s", str(args.warmup_s), "--window-ms", str(args.window_ms),
           "--max-windows", str(args.max_windows), "--json", report_path]
    try:
        start = os.times()
        bench = subprocess.run(cmd, capture_output=True, text=True)
        end = os.times()
    finally:
        code = server.stop()
    if bench.returncode != 0:
        sys.stderr.write(bench.stdout + bench.stderr + server.log())
        return None
    with open(report_path, encoding="utf-8") as f:
        step = json.load(f)["steps"][0]
    return {
        "gpus": n, "devices": devices, "concurrency": concurrency,
        "throughput_per_s": step["throughput_per_s"],
        "p50_ms": step["latency_us"]["p50"] / 1000.0,
        "p99_ms": step["latency_us"]["p99"] / 1000.0,
        "errors": sum(step["errors"].values()), "stable": step["stable"],
        "client_cpu_s": (end.children_user + end.children_system) -
                        (start.children_user + start.children_system),
        "wall_s": step["duration_s"], "server_exit": code,
        "server_log": [line.rstrip() for line in server.output if "loaded model" in line],
    }


def write_config(work, model):
    """A config that serves `model` only (the flags set the rest)."""
    path = os.path.join(work, "scaling.yaml")
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"models:\n  - name: {model}\n")
    return path


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", default="build", help="build tree with bin/dogserve, bin/dogctl")
    p.add_argument("--dogserve", help="dogserve binary (default: BUILD/bin/dogserve)")
    p.add_argument("--dogctl", help="dogctl binary (default: BUILD/bin/dogctl)")
    p.add_argument("--gpus", default="1,2,4,8", help="comma-separated GPU counts")
    p.add_argument("--backend", default="cuda")
    p.add_argument("--precision", default="", help="model precision (\"\": the backend's)")
    p.add_argument("--models-dir", default="models")
    p.add_argument("--model", default="vgg_fcn8s",
                   help="model to place (default: the default VGG model)")
    p.add_argument("--generate", default="600x600", help="grid size of the generated frames")
    p.add_argument("--sessions", type=int, default=2, help="sessions per device")
    p.add_argument("--max-batch", type=int, default=8)
    p.add_argument("--max-queue-delay-us", type=int, default=500)
    p.add_argument("--workers", type=int, default=max(2, os.cpu_count() or 2))
    p.add_argument("--per-gpu-concurrency", type=int, default=16)
    p.add_argument("--warmup-s", type=float, default=3)
    p.add_argument("--window-ms", type=int, default=3000)
    p.add_argument("--max-windows", type=int, default=6)
    p.add_argument("--min-efficiency", type=float, default=0.9)
    p.add_argument("--json", help="write the points as JSON")
    args = p.parse_args()

    counts = [int(x) for x in args.gpus.split(",") if x.strip()]
    if args.backend == "cuda":
        have = visible_gpus()
        if have == 0:
            sys.exit("no CUDA device visible (nvidia-smi -L); use --backend cpu --gpus 1")
        skipped = [n for n in counts if n > have]
        counts = [n for n in counts if n <= have]
        if skipped:
            print(f"skipping {skipped}: this machine has {have} GPU(s)")
    if 1 not in counts:
        sys.exit("--gpus must include 1 (the single-GPU reference)")
    dogserve = args.dogserve or dogload.find_binary(args.build, "dogserve")
    dogctl = args.dogctl or dogload.find_binary(args.build, "dogctl")

    points = []
    with tempfile.TemporaryDirectory() as work:
        for n in sorted(counts):
            print(f"{n} GPU(s): devices 0..{n - 1}, concurrency {args.per_gpu_concurrency * n} ...",
                  flush=True)
            point = run_point(args, n, dogserve, dogctl, work)
            if point is None:
                print(f"{n} GPU(s): the benchmark failed", file=sys.stderr)
                return 2
            points.append(point)
    single = points[0]["throughput_per_s"]
    for point in points:
        point["efficiency"] = point["throughput_per_s"] / (point["gpus"] * single) if single else 0
    rows = [[p["gpus"], p["concurrency"], f"{p['throughput_per_s']:.1f}", f"{p['p50_ms']:.2f}",
             f"{p['p99_ms']:.2f}", f"{p['efficiency']:.2f}", p["errors"],
             "yes" if p["stable"] else "no", f"{p['client_cpu_s']:.1f}"] for p in points]
    print(dogload.table(rows, ["GPUs", "concurrency", "frames/s", "p50 ms", "p99 ms",
                               "efficiency", "errors", "stable", "client CPU s"]))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"model": args.model, "backend": args.backend, "grid": args.generate,
                       "sessions_per_device": args.sessions, "max_batch": args.max_batch,
                       "points": points}, f, indent=1)
    missed = [p["gpus"] for p in points if p["efficiency"] < args.min_efficiency or p["errors"]]
    if missed:
        print(f"target missed at {missed} GPU(s): efficiency < {args.min_efficiency} or errors")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
