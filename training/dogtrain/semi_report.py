"""Report of the semi-supervised comparison (training/semi_supervised.sh, thesis §5.3).

    python3 -m dogtrain.semi_report --work WORK --iters N [--min-p P --min-cells C --min-nv V]

Reads WORK/runs/{start,without/eval,with/eval}/report.json (dogtrain.evaluate on the test split)
and the automatic labels (WORK/auto_shards) and, when WORK/unlabelled_truth exists (the
simulator's ground truth of the same recordings, which the labelling never saw), scores the
automatic labels against it. Writes WORK/semi_supervised.md and WORK/semi_supervised.json.
"""

import argparse
import json
import os

import numpy as np

from . import channels as ch
from . import data


def auto_label_quality(auto_root, truth_root):
    """Cell counts of the automatic labels and, with the simulator's truth, their precision and
    recall on the occupied cells."""
    auto = {s.meta["name"]: s for s in data.open_split(auto_root, "train")}
    out = {"frames": sum(len(s) for s in auto.values()), "recordings": len(auto)}
    occupied = dynamic = tp = fp = fn = 0
    truth = {}
    if truth_root and os.path.exists(os.path.join(truth_root, "manifest.json")):
        truth = {s.meta["name"]: s for s in data.open_split(truth_root, "train")}
    for name, shard in auto.items():
        occ = np.asarray(shard.occupied, dtype=bool)
        auto_dyn = np.asarray(shard.labels) == ch.DYNAMIC
        occupied += int(occ.sum())
        dynamic += int((auto_dyn & occ).sum())
        if name in truth:
            truth_dyn = np.asarray(truth[name].labels) == ch.DYNAMIC
            tp += int((auto_dyn & truth_dyn & occ).sum())
            fp += int((auto_dyn & ~truth_dyn & occ).sum())
            fn += int((~auto_dyn & truth_dyn & occ).sum())
    out["occupied_cells"] = occupied
    out["dynamic_cells"] = dynamic
    if truth:
        out["against_truth"] = {
            "precision": tp / (tp + fp) if tp + fp else 0.0,
            "recall": tp / (tp + fn) if tp + fn else 0.0,
            "truth_dynamic_cells": tp + fn,
        }
    return out


def load_report(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def row(name, report):
    cnn = report["overall"]["cnn"]
    fast = report["headings"]["faster_than_2mps"]["cnn"]
    return {"run": name, "auc": cnn["auc"], "f1": cnn["f1"], "precision": cnn["precision"],
            "recall": cnn["recall"], "accuracy": cnn["accuracy"],
            "heading_fast_mean_deg": fast["mean_deg"], "threshold": report["cnn_threshold"]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", required=True)
    p.add_argument("--iters", type=int, required=True)
    p.add_argument("--seed", type=int, default=1, help="seed of both trainings")
    p.add_argument("--min-p", type=float, default=0.0)
    p.add_argument("--min-cells", type=int, default=0)
    p.add_argument("--min-nv", type=float, default=0.0)
    a = p.parse_args(argv)
    runs = os.path.join(a.work, "runs")
    rows = [row("start (the labelling model)", load_report(os.path.join(runs, "start", "report.json"))),
            row("without: + N iterations on the labelled data (seed S)",
                load_report(os.path.join(runs, "without", "eval", "report.json"))),
            row("with: + N iterations on labelled + automatic labels (seed S)",
                load_report(os.path.join(runs, "with", "eval", "report.json")))]
    for r in rows:
        r["run"] = r["run"].replace(" N ", f" {a.iters} ").replace("seed S", f"seed {a.seed}")
    quality = auto_label_quality(os.path.join(a.work, "auto_shards"),
                                 os.path.join(a.work, "unlabelled_truth"))
    delta_auc = rows[2]["auc"] - rows[1]["auc"]
    delta_f1 = rows[2]["f1"] - rows[1]["f1"]
    verdict = ("helped" if delta_auc > 0.005 and delta_f1 > 0 else
               "hurt" if delta_auc < -0.005 and delta_f1 < 0 else "made no clear difference")
    result = {"iterations": a.iters, "seed": a.seed, "suppression": {"min_p": a.min_p, "min_cells": a.min_cells,
                                                      "min_normalized_velocity": a.min_nv},
              "auto_labels": quality, "runs": rows, "delta_auc": delta_auc, "delta_f1": delta_f1,
              "verdict": verdict}
    with open(os.path.join(a.work, "semi_supervised.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2)

    lines = ["# Semi-supervised comparison", "",
             f"Automatic labels: {quality['frames']} frames of {quality['recordings']} recordings, "
             f"{quality['dynamic_cells']} of {quality['occupied_cells']} occupied cells labelled "
             f"dynamic (suppression: p = m·v̄ ≥ {a.min_p}, ≥ {a.min_cells} cells, mean normalised "
             f"velocity ≥ {a.min_nv})."]
    if "against_truth" in quality:
        t = quality["against_truth"]
        lines.append(f"Against the simulator's truth of those frames (never used for training): "
                     f"precision {t['precision']:.3f}, recall {t['recall']:.3f} "
                     f"({t['truth_dynamic_cells']} truly dynamic occupied cells).")
    lines += ["", "| run | AUC | F1 | precision | recall | accuracy | heading error > 2 m/s |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['run']} | {r['auc']:.3f} | {r['f1']:.3f} | {r['precision']:.3f} | "
                     f"{r['recall']:.3f} | {100 * r['accuracy']:.1f} % | "
                     f"{r['heading_fast_mean_deg']:.0f}° |")
    lines += ["", f"With − without: AUC {delta_auc:+.3f}, F1 {delta_f1:+.3f}: the automatic labels "
              f"{verdict} (thesis §5.3: they did not help)."]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.work, "semi_supervised.md"), "w", encoding="utf-8") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
