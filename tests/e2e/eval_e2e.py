#!/usr/bin/env python3
"""`dogctl eval` against `python3 -m dogtrain.evaluate` on the same frames and imperfect truth.

dog_make_recording's truth is exactly what the baseline finds, so the truth is perturbed the way
annotators would: `dogctl label` pre-labels, one polygon per frame is deleted, another shifted by
a few cells and a few static cells are marked dynamic; `dogctl label import` writes the corrected
ground truth. Then
  * `dogctl eval GT.dogrec --models baseline` (served baseline), and
  * `dogctl dataset GT.dogrec --split test` + `python3 -m dogtrain.evaluate` (no checkpoint:
    the baseline alone, computed in NumPy)
must agree within 0.1 percentage points on accuracy, precision, recall and F1 (and exactly on the
cell counts), overall and per scenario; and the truth must really be imperfect.

  eval_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN --training DIR
"""

import argparse
import json
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "..", "client", "python"))
sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
import numpy as np  # noqa: E402

import dog_e2e  # noqa: E402
import dog_schemas  # noqa: E402
import dogclient  # noqa: E402
from dogclient import recording  # noqa: E402

FRAMES, ROWS, COLS, SEED = 4, 64, 80, 21
METRICS = ("accuracy", "precision", "recall", "f1")
TOLERANCE = 0.001  # 0.1 percentage points


def static_cells(rec, per_frame):
    """frame -> up to `per_frame` (row, col) of occupied cells the baseline calls static (BetP >=
    0.7, Mahalanobis distance < 3), spread over the grid."""
    out = {}
    for f in recording.read(rec).frames:
        g = dogclient.grid_to_arrays(f.grid)
        betp = g["occ_mass"] + 0.5 * (1.0 - g["occ_mass"] - g["free_mass"])
        det = g["var_vx"] * g["var_vy"] - g["cov_vxy"] ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            m2 = (g["var_vy"] * g["vel_x"] ** 2 - 2 * g["cov_vxy"] * g["vel_x"] * g["vel_y"]
                  + g["var_vx"] * g["vel_y"] ** 2) / det
        cells = np.argwhere((betp >= 0.75) & (det > 1e-6) & (m2 < 4.0))
        out[f.grid.frame_index] = [tuple(int(v) for v in c)
                                   for c in cells[::max(1, len(cells) // per_frame)][:per_frame]]
    return out


def perturb(coco_path, out_path, statics):
    """Deletes the first polygon of each image, shifts the next one 3 px right and adds one-cell
    polygons over static occupied cells (`statics`: frame -> cells). Returns the number of
    polygons changed or added."""
    with open(coco_path, encoding="utf-8") as f:
        coco = json.load(f)
    by_image, kept, changed = {}, [], 0
    for a in coco["annotations"]:
        by_image.setdefault(a["image_id"], []).append(a)
    next_id = max(a["id"] for a in coco["annotations"]) + 1
    for image in coco["images"]:
        for r, c in statics.get(image["frame_index"], []):
            kept.append({"id": next_id, "image_id": image["id"], "category_id": 1,
                         "segmentation": [[c, r, c + 1, r, c + 1, r + 1, c, r + 1]], "area": 1.0,
                         "bbox": [c, r, 1, 1], "iscrowd": 0,
                         "attributes": {"occluded": False, "heading_deg": 0}})
            next_id += 1
            changed += 1
    for annotations in by_image.values():
        changed += min(len(annotations), 2)
        for k, a in enumerate(annotations):
            if k == 0:
                continue
            if k == 1:
                seg = a["segmentation"][0]
                a["segmentation"] = [[v + 3.0 if i % 2 == 0 else v for i, v in enumerate(seg)]]
                a["bbox"][0] += 3.0
            kept.append(a)
    coco["annotations"] = kept
    with open(out_path, "w", encoding="utf-8") as f:
        json.dump(coco, f)
    return changed


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--training", required=True, help="folder holding the dogtrain package")
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_eval_") as tmp:
        rec = os.path.join(tmp, "input.dogrec")
        gt = os.path.join(tmp, "gt.dogrec")
        dog_e2e.run([a.make_recording, "--out", rec, "--frames", str(FRAMES), "--rows", str(ROWS),
                     "--cols", str(COLS), "--seed", str(SEED)])
        with dog_e2e.DogServe(a.dogserve) as server:
            dog_e2e.run([a.dogctl, "label", rec, "--task", "baseline", "--server",
                         server.address, "--out", os.path.join(tmp, "labels")], timeout_s=60)
            corrected = os.path.join(tmp, "corrected.json")
            changed = perturb(os.path.join(tmp, "labels", "annotations", "instances_default.json"),
                              corrected, static_cells(rec, 3))
            assert changed >= FRAMES, f"only {changed} polygons perturbed"
            dog_e2e.run([a.dogctl, "label", "import", corrected, "--recording", rec, "--out", gt],
                        timeout_s=60)
            cpp_dir = os.path.join(tmp, "cpp")
            proc = dog_e2e.run([a.dogctl, "eval", gt, "--models", "baseline", "--server",
                                server.address, "--out", cpp_dir], timeout_s=60)
            print(proc.stdout, end="")

        cpp = dog_schemas.validate_file(os.path.join(cpp_dir, "report.json"),
                                        "eval_report.schema.json")
        shards = os.path.join(tmp, "shards")
        dog_e2e.run([a.dogctl, "dataset", gt, "--split", "test", "--out", shards], timeout_s=60)
        py_dir = os.path.join(tmp, "py")
        env = dict(os.environ, PYTHONPATH=a.training, PYTHONDONTWRITEBYTECODE="1")
        dog_e2e.run([sys.executable, "-m", "dogtrain.evaluate", "--data", shards, "--out", py_dir,
                     "--device", "cpu"], timeout_s=120, env=env)
        with open(os.path.join(py_dir, "report.json"), encoding="utf-8") as f:
            py = json.load(f)

        (method,) = [m["name"] for m in cpp["methods"]]
        pairs = [("overall", cpp["overall"][method], py["overall"])]
        assert sorted(cpp["per_scenario"]) == sorted(py["per_scenario"]), (
            sorted(cpp["per_scenario"]), sorted(py["per_scenario"]))
        for scenario in sorted(py["per_scenario"]):
            pairs.append((scenario, cpp["per_scenario"][scenario][method],
                          py["per_scenario"][scenario]))
        for where, c, p_ in pairs:
            b = p_["baseline"]
            assert c["occupied_cells"] == p_["occupied_cells"], (where, c["occupied_cells"],
                                                                 p_["occupied_cells"])
            assert c["dynamic_cells"] == p_["dynamic_cells"], (where, c["dynamic_cells"],
                                                               p_["dynamic_cells"])
            for m in METRICS:
                assert abs(c[m] - b[m]) <= TOLERANCE, (
                    f"{where}: {m} dogctl eval {100 * c[m]:.3f}% vs dogtrain.evaluate "
                    f"{100 * b[m]:.3f}%")
            print(f"{where}: " + ", ".join(f"{m} {100 * c[m]:.2f}% = {100 * b[m]:.2f}%"
                                           for m in METRICS))
        overall = cpp["overall"][method]
        assert overall["accuracy"] < 0.99 and overall["fp"] > 0 and overall["fn"] > 0, (
            f"truth not imperfect enough: accuracy {overall['accuracy']}, fp {overall['fp']}, "
            f"fn {overall['fn']}")


if __name__ == "__main__":
    main()
