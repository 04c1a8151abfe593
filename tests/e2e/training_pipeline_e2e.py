#!/usr/bin/env python3
"""training/pipeline.sh end to end at toy sizes on the CPU, in two slices: the first stops after
one iteration with a resumable checkpoint and exports nothing; the same command again continues
the training, then evaluates, runs the error analysis, exports and writes the card. Every step
must leave its artefact: the shards (with
objects.json), the run's checkpoint, history and reports, the exported model with its metadata
and a card holding the test metrics, the error analysis and the pictures it names. A third run
with WARM_START continues from the exported model and says so in its card; a fourth, of
alex_fcn4s, starts incrementally from that export.

  training_pipeline_e2e.py --bin DIR --source DIR
"""

import argparse
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bin", required=True, help="folder holding dogsim and dogctl")
    p.add_argument("--source", required=True, help="the repository (training/pipeline.sh)")
    a = p.parse_args()
    with dog_e2e.temp_dir("dog_e2e_pipeline_") as work:
        env = dict(os.environ, BIN=a.bin, WORK=work, MODELS=os.path.join(work, "models"),
                   PYTHON=sys.executable, DEVICE="cpu", ARCHS="alex_fcn32s", ROWS="96", COLS="96",
                   PARTICLES="20000", NEWBORN="2000", FRAMES="4", TRAIN_SEEDS="1", ITERS="4",
                   BATCH="2", CROP="64", WORKERS="0", ROTATION_STEP="0", ALEX_WIDTH="8",
                   FC_SIZE="16", ERROR_FRAME_STEP="2", VERSION="7", SIM_THREADS="2",
                   BASE_SEED="3")
        pipeline = ["bash", os.path.join(a.source, "training", "pipeline.sh")]
        # A first slice stops after its first iteration: a resumable checkpoint, nothing exported.
        first = dog_e2e.run(pipeline, timeout_s=240, env=dict(env, STOP_AFTER="0.001"))
        assert "training not finished yet" in first.stdout, first.stdout[-2000:]
        assert not os.path.exists(os.path.join(work, "models")), "exported before finishing"
        with open(os.path.join(work, "runs", "alex_fcn32s", "history.json"),
                  encoding="utf-8") as f:
            sliced = json.load(f)
        assert sliced["finished"] is False and sliced["config"]["iterations_done"] < 4, sliced
        # The same command again continues the training (no new data) and finishes the run.
        proc = dog_e2e.run(pipeline, timeout_s=240, env=env)
        steps = re.findall(r"^== (\w+)", proc.stdout, re.M)
        assert steps == ["train", "evaluate", "where", "export", "done"], (steps,
                                                                           proc.stdout[-2000:])

        with open(os.path.join(work, "shards", "manifest.json"), encoding="utf-8") as f:
            recordings = json.load(f)["recordings"]
        # 5 families x (1 train + 4 validation + 4 test) seeds: four validation and four test
        # seeds per family by default.
        splits = [r["split"] for r in recordings]
        assert (splits.count("train"), splits.count("validation"), splits.count("test")) == (
            5, 20, 20), recordings
        # BASE_SEED is the first seed of every split and family (dogsim's seed plan: base +
        # 1 000 000 per split + 1 000 per family + k).
        seeds = {(r["split"], r["seed"] % 1000) for r in recordings}
        assert seeds == {("train", 3)} | {(s, 3 + k) for s in ("validation", "test")
                                          for k in range(4)}, seeds
        for r in recordings:
            with open(os.path.join(work, "shards", r["name"], "objects.json"),
                      encoding="utf-8") as f:
                assert len(json.load(f)["frames"]) == 4, r["name"]

        run = os.path.join(work, "runs", "alex_fcn32s")
        for name in ("checkpoint.pt", "history.json", "learning_curve.png", "eval/report.json",
                     "errors/errors.json", "errors/errors.png"):
            assert os.path.exists(os.path.join(run, name)), f"pipeline left no {name}"
        with open(os.path.join(run, "history.json"), encoding="utf-8") as f:
            history = json.load(f)
        assert history["finished"] is True and history["config"]["iterations_done"] == 4, history
        assert history["config"]["resume"].endswith("checkpoint.pt"), history["config"]
        with open(os.path.join(run, "errors", "errors.json"), encoding="utf-8") as f:
            errors = json.load(f)
        with open(os.path.join(run, "eval", "report.json"), encoding="utf-8") as f:
            report = json.load(f)
        assert errors["cnn_threshold"] == report["cnn_threshold"], (errors["cnn_threshold"],
                                                                    report["cnn_threshold"])

        model = os.path.join(work, "models", "alex_fcn32s", "7")
        assert os.path.getsize(os.path.join(model, "model.onnx")) > 0
        with open(os.path.join(model, "model.md"), encoding="utf-8") as f:
            card = f.read()
        for section in ("## Recipe", "## Test split", "## Where the false positives are"):
            assert section in card, f"card has no '{section}'"
        for picture in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", card):
            assert os.path.exists(os.path.join(model, picture)), f"card names missing {picture}"

        # WARM_START: a fresh run continues from the highest exported version of its arch.
        os.rename(run, run + ".first")
        warm = dog_e2e.run(pipeline, timeout_s=240,
                           env=dict(env, WARM_START=os.path.join(work, "models"), VERSION="8",
                                    ERROR_FRAME_STEP="0"))
        assert re.search(r"warm start: \d+ tensors from .*alex_fcn32s/7/model\.onnx",
                         warm.stdout), warm.stdout[-2000:]
        with open(os.path.join(work, "models", "alex_fcn32s", "8", "model.md"),
                  encoding="utf-8") as f:
            warm_card = f.read()
        assert "| warm start | the weights of `alex_fcn32s/7/model.onnx`" in warm_card, warm_card
        # An arch with no export of its own starts incrementally from its family's 32s export.
        finer = dog_e2e.run(pipeline, timeout_s=240,
                            env=dict(env, ARCHS="alex_fcn4s", VERSION="1", ERROR_FRAME_STEP="0",
                                     WARM_START=os.path.join(work, "models")))
        assert re.search(r"alex_fcn4s: no export of its own .*; starting incrementally from "
                         r".*alex_fcn32s/8/model\.onnx", finer.stdout), finer.stdout[-2000:]
        with open(os.path.join(work, "models", "alex_fcn4s", "1", "model.md"),
                  encoding="utf-8") as f:
            finer_card = f.read()
        assert "incremental from `alex_fcn32s`" in finer_card, finer_card
        print(f"pipeline.sh: stopped after {sliced['config']['iterations_done']} iteration(s), "
              f"resumed to 4; {len(recordings)} shards, model and card with the error analysis; "
              f"warm start from it; alex_fcn4s incrementally from it")


if __name__ == "__main__":
    main()
