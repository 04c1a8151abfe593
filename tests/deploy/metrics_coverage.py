#!/usr/bin/env python3
"""Every metric that the Prometheus rules, the Grafana dashboard and the Kubernetes HPA /
prometheus-adapter rule query is exported by a running dogserve.

Starts the built dogserve with a models directory holding the fixture CNN alex_fcn32s (as
alex_fcn32s/1/model.onnx; fixture grids are 60 x 90), so that the model-level families exist
(dog_model_loaded, dog_model_memory_bytes, dog_batch_size, ...). Sends Baseline frames (unary and
over a Stream), Segment frames with compare_with_baseline (the disagreement histogram), an
unknown model name (dog_rejected_requests_total) and a latest_wins Stream burst until a frame is
skipped as stale; then scrapes /metrics and checks each referenced name against the samples:
plain names must have samples; `_bucket`, `_sum` and `_count` must belong to a histogram family
with such samples. Label names used in selectors must occur on that metric's samples, and
`stage` values must be stages the server reports. Recording rule names (level:metric:ops) must
be defined by the recording rules.

  metrics_coverage.py --dogserve BIN --dogctl BIN --make-recording BIN --py-gen DIR
"""

import argparse
import os
import re
import shutil
import struct
import sys
import time

import deploy_util as du
import dog_e2e

TARGET_LABELS = {"job", "instance", "namespace", "pod"}  # added by Prometheus / the adapter
FIXTURE_MODEL = os.path.join(du.REPO, "tests", "fixtures", "models", "alex_fcn32s", "model.onnx")
ROWS, COLS = 60, 90  # the fixture models' grid size


def parse_exposition(text):
    """{sample name: [label dict]}, {family: type}."""
    samples, types = {}, {}
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(None, 3)
            types[name] = kind.strip()
        elif line and not line.startswith("#"):
            m = re.match(r"([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([^}]*)\})?\s", line)
            if not m:
                continue
            labels = dict(re.findall(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"',
                                     m.group(3) or ""))
            samples.setdefault(m.group(1), []).append(labels)
    return samples, types


def cnn_grid(grid_pb2, frame_index):
    """A 60 x 90 DOG: free space, a wall and a block moving along +x."""
    n = ROWS * COLS
    planes = {k: [0.0] * n for k in ("occ_mass", "free_mass", "vel_x", "vel_y", "var_vx",
                                      "var_vy", "cov_vxy")}
    for i in range(n):
        planes["free_mass"][i] = 0.9
    def paint(r0, r1, c0, c1, vx):
        for r in range(r0, r1):
            for c in range(c0, c1):
                i = r * COLS + c
                planes["occ_mass"][i], planes["free_mass"][i] = 0.95, 0.0
                planes["vel_x"][i], planes["var_vx"][i], planes["var_vy"][i] = vx, 0.1, 0.1
    paint(50, 54, 5, 85, 0.0)
    c0 = 10 + 3 * (frame_index % 20)
    paint(20, 26, c0, c0 + 8, 6.0)
    grid = grid_pb2.DogGrid(rows=ROWS, cols=COLS, cell_size_m=0.15, timestamp_us=frame_index,
                            frame_index=frame_index, source_id="deploy-metrics")
    for name, values in planes.items():
        getattr(grid, name).CopyFrom(grid_pb2.Plane(
            dtype=grid_pb2.PLANE_DTYPE_FLOAT32, data=struct.pack(f"<{n}f", *values)))
    return grid


def cnn_traffic(address, py_gen, metrics_url):
    """Segment with compare_with_baseline, an unknown model, latest_wins streams until stale."""
    sys.path.insert(0, py_gen)
    import grpc  # noqa: E402 (Debian python3-grpcio)
    from dog.v1 import grid_pb2, inference_pb2, inference_pb2_grpc  # noqa: E402

    with grpc.insecure_channel(address) as channel:
        stub = inference_pb2_grpc.DogInferenceStub(channel)
        for i in range(4):
            reply = stub.Segment(inference_pb2.InferenceRequest(
                model_name="alex_fcn32s", grid=cnn_grid(grid_pb2, i), omit_probability=True,
                compare_with_baseline=True), timeout=20)
            du.check(reply.HasField("comparison"), "Segment with compare_with_baseline: "
                     "no comparison in the answer")
        try:
            stub.Segment(inference_pb2.InferenceRequest(model_name="no_such_model",
                                                        grid=cnn_grid(grid_pb2, 0)), timeout=20)
            raise du.Failure("a request for an unknown model was answered")
        except grpc.RpcError as e:
            du.check(e.code() == grpc.StatusCode.NOT_FOUND, f"unknown model: {e.code()}")
        grids = [cnn_grid(grid_pb2, i) for i in range(24)]
        deadline = time.monotonic() + 30
        while True:
            requests = [inference_pb2.StreamRequest(
                sequence=i, task=inference_pb2.TASK_SEGMENT, latest_wins=True,
                request=inference_pb2.InferenceRequest(model_name="alex_fcn32s", grid=g,
                                                       omit_probability=True))
                for i, g in enumerate(grids)]
            answers = list(stub.Stream(iter(requests), timeout=30))
            du.check(len(answers) == len(requests), f"stream: {len(answers)} answers for "
                     f"{len(requests)} frames")
            if "dog_stream_stale_frames_dropped_total{" in dog_e2e.http_get(metrics_url):
                return
            du.check(time.monotonic() < deadline,
                     "no latest_wins frame was skipped as stale within 30 s")


def main():
    p = argparse.ArgumentParser()
    for flag in ("dogserve", "dogctl", "make-recording", "py-gen"):
        p.add_argument(f"--{flag}", required=True)
    a = p.parse_args()

    refs = []  # (where, expr)
    rule_exprs, recorded = du.rule_exprs()
    refs += rule_exprs + du.dashboard_exprs() + du.k8s_metric_refs()
    names = {}
    for where, expr in refs:
        for name in du.metric_names(expr):
            names.setdefault(name, where)
    du.check(len([n for n in names if n.startswith("dog_")]) >= 8,
             f"too few metric names found in rules and dashboard (parser broken?): {names}")

    with dog_e2e.temp_dir("dog_deploy_metrics_") as tmp:
        models = os.path.join(tmp, "models")
        os.makedirs(os.path.join(models, "alex_fcn32s", "1"))
        shutil.copy(FIXTURE_MODEL, os.path.join(models, "alex_fcn32s", "1", "model.onnx"))
        recording = os.path.join(tmp, "frames.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", "6", "--rows", "64",
                     "--cols", "64", "--seed", "5"])
        # One worker and one session: queued frames wait long enough to be superseded.
        args = ["--models-dir", models, "--model-scan", "true", "--backend", "cpu",
                "--workers", "1", "--model-defaults.sessions", "1",
                "--model-defaults.max-batch", "2"]
        with dog_e2e.DogServe(a.dogserve, args) as server:
            du.check("alex_fcn32s" in server.log(), f"fixture model not loaded:\n{server.log()}")
            base = [a.dogctl, "replay", recording, "--server", server.address]
            dog_e2e.run(base + ["--task", "baseline"], timeout_s=60)
            dog_e2e.run(base + ["--task", "baseline", "--stream"], timeout_s=60)
            cnn_traffic(server.address, a.py_gen, server.metrics_url)
            text = dog_e2e.http_get(server.metrics_url)
    samples, types = parse_exposition(text)

    problems = []
    for name, where in sorted(names.items()):
        if ":" in name:
            if name not in recorded:
                problems.append(f"{name} ({where}): no recording rule defines it")
            continue
        family = re.sub(r"_(bucket|sum|count)$", "", name)
        if name in samples:
            if family != name and name not in types and types.get(family) != "histogram":
                problems.append(f"{name} ({where}): {family} is not a histogram")
            continue
        problems.append(f"{name} ({where}): not exported (families: "
                        f"{', '.join(sorted(types))})")

    stages = {l.get("stage") for l in samples.get("dog_request_duration_seconds_count", [])}
    for where, expr in refs:
        for metric, matchers in du.selectors(expr):
            if ":" in metric or metric not in samples:
                continue
            present = set().union(*[set(l) for l in samples[metric]])
            for label, op, value in matchers:
                if label not in present and label not in TARGET_LABELS:
                    problems.append(f"{where}: {metric} has no label {label!r} "
                                    f"(labels: {sorted(present)})")
                if label == "stage" and op in ("=", "!=") and value not in stages:
                    problems.append(f"{where}: stage {value!r} is not reported "
                                    f"(stages: {sorted(s for s in stages if s)})")

    for name in sorted(names):
        print(f"  {'recording rule' if ':' in name else 'exported':15s} {name}")
    if problems:
        raise du.Failure("\n".join(problems))
    print(f"metrics_coverage: {len(names)} referenced names, all exported or recorded: OK")


if __name__ == "__main__":
    du.run_main(main)
