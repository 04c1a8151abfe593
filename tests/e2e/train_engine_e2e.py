#!/usr/bin/env python3
"""Train -> export -> serve -> evaluate, end to end on the CPU: the numbers of a model evaluated in
PyTorch (`python3 -m dogtrain.evaluate --checkpoint`) and in the C++ engine (`dogctl eval` against
dogserve serving the exported ONNX) must agree.

  1. `dog_make_recording` frames with ground truth -> `dogctl dataset` shards (train and test);
  2. `dogtrain.train` a tiny alex_fcn32s with orientation heads and batch norm for a few
     iterations, `dogtrain.evaluate` it at a fixed threshold, `dogtrain.export` it (batch norm
     folded, metadata attached);
  3. dogserve loads the exported model (cpu backend); `dogctl eval --models baseline,M`.
Cell counts must be equal and accuracy, precision, recall and F1 of the CNN within 0.1
percentage points, overall and per scenario; the model must label some cells dynamic and some
static (a model stuck at one class would make the comparison vacuous). With
--alex-conv1-stride 2 the net is the shipped AlexNet's variant (first convolution at stride 2,
then a 3 x 3/2 max pool; export metadata dog.conv1 = 11x11/2).

  train_engine_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN --training DIR
      [--alex-conv1-stride 4|2]
"""

import argparse
import json
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
import dog_e2e  # noqa: E402
import dog_schemas  # noqa: E402

ROWS, COLS = 60, 90  # not multiples of the stride: both sides pad with the unknown encoding
METRICS = ("accuracy", "precision", "recall", "f1")
TOLERANCE = 0.001  # 0.1 percentage points
THRESHOLD = "0.5"
MODEL = "tiny_alex"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--training", required=True, help="folder holding the dogtrain package")
    p.add_argument("--alex-conv1-stride", default="4", choices=("4", "2"))
    a = p.parse_args()
    env = dict(os.environ, PYTHONPATH=a.training, PYTHONDONTWRITEBYTECODE="1")
    py = [sys.executable, "-m"]

    with dog_e2e.temp_dir("dog_e2e_train_") as tmp:
        recs = {}
        for split, seed, frames in (("train", 31, 6), ("test", 32, 3)):
            recs[split] = os.path.join(tmp, f"{split}.dogrec")
            dog_e2e.run([a.make_recording, "--out", recs[split], "--frames", str(frames),
                         "--rows", str(ROWS), "--cols", str(COLS), "--seed", str(seed)])
        train_shards, test_shards = os.path.join(tmp, "train"), os.path.join(tmp, "test")
        dog_e2e.run([a.dogctl, "dataset", recs["train"], "--split", "train", "--out",
                     train_shards], timeout_s=60)
        dog_e2e.run([a.dogctl, "dataset", recs["test"], "--split", "test", "--out", test_shards],
                    timeout_s=60)
        run = os.path.join(tmp, "run")
        dog_e2e.run(py + ["dogtrain.train", "--data", train_shards, "--out", run, "--arch",
                          "alex_fcn32s", "--width", "8", "--fc-size", "16", "--heads", "--iters",
                          "30", "--batch", "2", "--crop", "0", "--lr", "3e-3", "--workers", "0",
                          "--log-every", "10", "--device", "cpu", "--alex-conv1-stride",
                          a.alex_conv1_stride], timeout_s=180, env=env)
        checkpoint = os.path.join(run, "checkpoint.pt")
        py_dir = os.path.join(tmp, "py")
        dog_e2e.run(py + ["dogtrain.evaluate", "--data", test_shards, "--checkpoint", checkpoint,
                          "--threshold", THRESHOLD, "--out", py_dir, "--device", "cpu"],
                    timeout_s=120, env=env)
        with open(os.path.join(py_dir, "report.json"), encoding="utf-8") as f:
            py_report = json.load(f)
        models = os.path.join(tmp, "models")
        proc = dog_e2e.run(py + ["dogtrain.export", "--checkpoint", checkpoint, "--out",
                                 os.path.join(models, MODEL, "1"), "--rows", str(ROWS), "--cols",
                                 str(COLS), "--threshold", THRESHOLD], timeout_s=120, env=env)
        ops = json.loads(proc.stdout.strip().splitlines()[-1])["ops"]
        assert "BatchNormalization" not in ops, f"batch norm not folded: {ops}"
        import onnx  # only here: the engine side of the test needs no Python ONNX
        exported = onnx.load(os.path.join(models, MODEL, "1", "model.onnx"))
        conv1 = {p.key: p.value for p in exported.metadata_props}.get("dog.conv1")
        assert conv1 == f"11x11/{a.alex_conv1_stride}", f"dog.conv1 is {conv1!r}"
        first = next(n for n in exported.graph.node if n.op_type == "Conv")
        strides = next(list(x.ints) for x in first.attribute if x.name == "strides")
        assert strides == [int(a.alex_conv1_stride)] * 2, f"first Conv strides {strides}"

        args = ["--models-dir", models, "--model-scan", "true", "--backend", "cpu"]
        cpp_dir = os.path.join(tmp, "cpp")
        with dog_e2e.DogServe(a.dogserve, args) as server:
            assert MODEL in server.log(), f"{MODEL} not loaded:\n{server.log()}"
            proc = dog_e2e.run([a.dogctl, "eval", recs["test"], "--models", f"baseline,{MODEL}",
                                "--server", server.address, "--deadline-ms", "20000", "--out",
                                cpp_dir], timeout_s=60)
            print(proc.stdout, end="")
        cpp = dog_schemas.validate_file(os.path.join(cpp_dir, "report.json"),
                                        "eval_report.schema.json")

        pairs = [("overall", cpp["overall"][MODEL], py_report["overall"])]
        assert sorted(cpp["per_scenario"]) == sorted(py_report["per_scenario"]), (
            sorted(cpp["per_scenario"]), sorted(py_report["per_scenario"]))
        for scenario in sorted(py_report["per_scenario"]):
            pairs.append((scenario, cpp["per_scenario"][scenario][MODEL],
                          py_report["per_scenario"][scenario]))
        for where, c, p_ in pairs:
            assert c["occupied_cells"] == p_["occupied_cells"], (where, c, p_)
            assert c["dynamic_cells"] == p_["dynamic_cells"], (where, c, p_)
            torch_side = p_["cnn"]
            for m in METRICS:
                assert abs(c[m] - torch_side[m]) <= TOLERANCE, (
                    f"{where}: {m} engine (dogctl eval) {100 * c[m]:.3f}% vs PyTorch "
                    f"(dogtrain.evaluate) {100 * torch_side[m]:.3f}%")
            print(f"{where}: " + ", ".join(
                f"{m} engine {100 * c[m]:.2f}% = torch {100 * torch_side[m]:.2f}%"
                for m in METRICS))
        overall = cpp["overall"][MODEL]
        assert overall["tp"] + overall["fp"] > 0 and overall["tn"] + overall["fn"] > 0, (
            f"the model labels every occupied cell alike: {overall}")


if __name__ == "__main__":
    main()
