#!/usr/bin/python3
"""scripts/gpu_scaling.py without a GPU: on the cpu backend (one device) with a fixture model it
starts dogserve with the model placed on device 0, benchmarks it through dogctl bench, and writes
a JSON point with throughput, p50, p99 and efficiency 1.0; it refuses a --gpus list without the
single-device reference."""

import argparse
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                      "gpu_scaling.py")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--fixture", required=True, help="a fixture model folder (model.onnx)")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        os.makedirs(os.path.join(tmp, "models", "fx", "1"))
        shutil.copy(os.path.join(a.fixture, "model.onnx"), os.path.join(tmp, "models", "fx", "1"))
        out = os.path.join(tmp, "scaling.json")
        common = [sys.executable, SCRIPT, "--dogserve", a.dogserve, "--dogctl", a.dogctl,
                  "--backend", "cpu", "--models-dir", os.path.join(tmp, "models"), "--model",
                  "fx", "--generate", "60x90", "--workers", "1", "--sessions", "1"]
        proc = dog_e2e.run(common + ["--gpus", "1", "--per-gpu-concurrency", "2", "--warmup-s",
                                     "0.3", "--window-ms", "500", "--max-windows", "2",
                                     "--min-efficiency", "0", "--json", out], timeout_s=240)
        assert "GPUs  concurrency  frames/s" in proc.stdout, proc.stdout
        with open(out, encoding="utf-8") as f:
            report = json.load(f)
        assert report["model"] == "fx" and report["sessions_per_device"] == 1, report
        (point,) = report["points"]
        assert point["gpus"] == 1 and point["devices"] == "0", point
        assert point["throughput_per_s"] > 0 and 0 < point["p50_ms"] <= point["p99_ms"], point
        assert point["errors"] == 0 and point["efficiency"] == 1.0, point
        assert point["server_exit"] == 0, point
        assert any("1 session(s) on cpu" in line for line in point["server_log"]), point
        bad = dog_e2e.run(common + ["--gpus", "2"], check=False)
        assert bad.returncode != 0 and "--gpus must include 1" in bad.stderr, bad.stderr
    print("PASS: gpu_scaling.py on the cpu backend")


if __name__ == "__main__":
    dog_e2e.run_main(main)
