#!/usr/bin/env python3
"""The CNN path of dogctl: dogserve serving one fixture model with orientation heads
(tests/fixtures/models/alex_fcn4s_orient, 60 x 90 inputs) from a models-dir prepared here.

  * `dogctl label --task orient --model M`: schema-valid COCO whose polygons and CNN headings are
    exactly those of the server's Orient objects (from `dogctl replay --task orient --out`);
  * `dogctl eval --models baseline,M`: schema-valid report with a CNN method with orientation
    heads whose confusion counts equal those recomputed here from the replayed P(dynamic) plane,
    the recording's ground truth and the model's decision threshold.

  cnn_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN --model-dir DIR   (DOG_PY_GEN set)
"""

import argparse
import os
import shutil
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "..", "client", "python"))
sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
import dog_e2e  # noqa: E402
import dog_schemas  # noqa: E402
import label_geometry as geo  # noqa: E402
import dogclient  # noqa: E402
from dogclient import recording  # noqa: E402

FRAMES, ROWS, COLS, SEED = 3, 60, 90, 13  # the fixture models take 60 x 90 grids


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--model-dir", required=True, help="fixture folder holding model.onnx")
    a = p.parse_args()
    model = os.path.basename(os.path.normpath(a.model_dir))

    with dog_e2e.temp_dir("dog_e2e_cnn_") as tmp:
        models = os.path.join(tmp, "models")
        os.makedirs(os.path.join(models, model, "1"))
        shutil.copy(os.path.join(a.model_dir, "model.onnx"),
                    os.path.join(models, model, "1", "model.onnx"))
        rec = os.path.join(tmp, "input.dogrec")
        results = os.path.join(tmp, "results.dogrec")
        out = os.path.join(tmp, "labels")
        report_dir = os.path.join(tmp, "eval")
        dog_e2e.run([a.make_recording, "--out", rec, "--frames", str(FRAMES), "--rows", str(ROWS),
                     "--cols", str(COLS), "--seed", str(SEED)])
        args = ["--models-dir", models, "--model-scan", "true", "--backend", "cpu"]
        with dog_e2e.DogServe(a.dogserve, args) as server:
            assert model in server.log(), f"{model} not loaded:\n{server.log()}"
            common = ["--server", server.address, "--deadline-ms", "20000"]
            dog_e2e.run([a.dogctl, "replay", rec, "--task", "orient", "--model", model, "--out",
                         results] + common, timeout_s=60)
            proc = dog_e2e.run([a.dogctl, "label", rec, "--task", "orient", "--model", model,
                                "--out", out] + common, timeout_s=60)
            print(proc.stdout, end="")
            proc = dog_e2e.run([a.dogctl, "eval", rec, "--models", f"baseline,{model}",
                                "--out", report_dir] + common, timeout_s=60)
            print(proc.stdout, end="")

        frames = recording.read(results).frames
        assert len(frames) == FRAMES and all(f.result for f in frames), "replay results incomplete"
        expected, objects = {}, 0
        for f in frames:
            assert f.result.model_name == model, f.result.model_name
            items = []
            for o in f.result.objects:
                assert o.HasField("heading_cnn_rad"), f"frame {f.grid.frame_index}: no CNN heading"
                items.append((geo.corner_polygon(f.grid, o.hull),
                              geo.heading_degrees(o.heading_cnn_rad)))
            expected[f.grid.frame_index] = sorted(items, key=lambda t: sorted(t[0]))
            objects += len(items)

        coco = dog_schemas.validate_file(os.path.join(out, "annotations", "instances_default.json"),
                                         "coco_instances.schema.json")
        dog_schemas.validate_file(os.path.join(out, "labelstudio", "tasks.json"),
                                  "labelstudio_tasks.schema.json")
        assert model in coco["info"]["contributor"], coco["info"]
        frame_of = {im["id"]: im["frame_index"] for im in coco["images"]}
        got = {i: [] for i in expected}
        for ann in coco["annotations"]:
            flat = ann["segmentation"][0]
            got[frame_of[ann["image_id"]]].append(
                (geo.vertex_set(zip(flat[0::2], flat[1::2])), ann["attributes"]["heading_deg"]))
        got = {k: sorted(v, key=lambda t: sorted(t[0])) for k, v in got.items()}
        assert got == expected, f"COCO polygons differ from the Orient objects:\n{got}\n{expected}"
        print(f"label --task orient: {objects} polygons with CNN headings match the server")

        report = dog_schemas.validate_file(os.path.join(report_dir, "report.json"),
                                           "eval_report.schema.json")
        methods = {m["name"]: m for m in report["methods"]}
        assert set(methods) == {"nuss_baseline", model}, methods
        cnn = methods[model]
        assert cnn["kind"] == "cnn" and cnn["orientation_heads"], cnn
        m = report["overall"][model]
        assert m["frames"] == FRAMES, m
        assert "cnn" in m["headings"] or any("cnn" in k for k in m["headings"]), m["headings"]
        assert report["overall"]["nuss_baseline"]["occupied_cells"] == m["occupied_cells"]

        # Confusion counts recomputed from the replayed probability plane and the truth.
        truth_frames = recording.read(rec).frames
        tp = fp = tn = fn = 0
        for f, t in zip(frames, truth_frames):
            res = dogclient.response_to_arrays(f.result)
            assert res.dynamic_probability is not None, "Orient response without P(dynamic)"
            g = dogclient.grid_to_arrays(f.grid)
            occupied = g["occ_mass"] + 0.5 * (1 - g["occ_mass"] - g["free_mass"]) >= np.float32(
                report["occupancy_threshold"])
            truth = np.frombuffer(t.truth.cell_class, np.uint8).reshape(ROWS, COLS) == 2
            pred = res.dynamic_probability >= np.float32(cnn["threshold"])
            tp += int((pred & truth & occupied).sum())
            fp += int((pred & ~truth & occupied).sum())
            fn += int((~pred & truth & occupied).sum())
            tn += int((~pred & ~truth & occupied).sum())
        counts = {"tp": tp, "fp": fp, "tn": tn, "fn": fn}
        assert counts == {k: m[k] for k in counts}, (counts, {k: m[k] for k in counts})
        print(f"eval {model}: accuracy {100 * m['accuracy']:.2f}%, counts {counts} recomputed")


if __name__ == "__main__":
    main()
