"""Where a model's errors are, on the occupied cells of a split: for every false-positive cell its
distance to the nearest cell of a moving object (ground truth dynamic) and the DOG's mean speed
there; the speeds of the false negatives; overall and per scenario family, for the CNN and for
the Nuss baseline; and a picture of the frame with the most CNN false positives.

    python3 -m dogtrain.error_analysis --data DATASET --checkpoint RUN/checkpoint.pt \\
        --report RUN/eval/report.json --out DIR [--split test] [--frame-step 8]

Where the shards hold objects.json (`dogctl dataset`), each blob of false positives is also
attributed to the nearest ground-truth object within `--near-m` (moving or standing, by class).
A diagnostic beside `dogtrain.evaluate`, at the decision threshold of its report (or
`--threshold`); the metrics themselves are evaluate's (and `dogctl eval`'s). Writes
`errors.json` and `errors.png` (occupied cells grey, true positives green, false positives red,
false negatives blue) to DIR and prints a table.
"""
import argparse
import json
import os

import numpy as np
import torch
from scipy import ndimage

from . import channels as ch
from . import data, encoding, evaluate, plots

# Upper edges, in cells, of the false positives' distance bins; the last bin is open.
DISTANCE_EDGES_CELLS = (1.5, 3.0, 5.0, 10.0, 20.0, 50.0)


def bin_label(b):
    """"< 1.5", "1.5–3", ..., "≥ 50": the cell range of one `by_distance` bin."""
    if b["to_cells"] is None:
        return f"≥ {b['from_cells']:g}"
    return f"< {b['to_cells']:g}" if not b["from_cells"] else \
        f"{b['from_cells']:g}–{b['to_cells']:g}"


def truth_distance(labels):
    """Per cell, the distance in cells to the nearest ground-truth dynamic cell (infinite
    everywhere when the frame has none)."""
    if (labels == ch.DYNAMIC).any():
        return ndimage.distance_transform_edt(labels != ch.DYNAMIC)
    return np.full(labels.shape, np.inf)


def frame_errors(pred_dynamic, labels, occupied, speed, objects=None, near_cells=20.0,
                 distance=None):
    """One frame's errors on occupied cells. pred_dynamic, occupied: bool [H, W]; labels: the
    ground-truth classes; speed: the DOG's mean speed [H, W] in m/s; distance: truth_distance
    (labels), computed here when not given. With the frame's ground-truth objects
    (`Shard.objects`), also the false positives by what they lie near, up to `near_cells` cells
    away (attribute_false_positives)."""
    truth = (labels == ch.DYNAMIC) & occupied
    pred = pred_dynamic & occupied
    fp, fn = pred & ~truth, truth & ~pred
    if distance is None:
        distance = truth_distance(labels)
    return {"tp": int((pred & truth).sum()), "fp_distance": distance[fp], "fp_speed": speed[fp],
            "fn_speed": speed[fn],
            "fp_near": None if objects is None else attribute_false_positives(fp, objects,
                                                                               near_cells)}


def polygon_distance(point, polygon):
    """Distance from `point` (row, col) to the polygon [[row, col], ...] (0 inside it), in cells."""
    v = np.asarray(polygon, np.float64)
    if len(v) == 0:
        return np.inf
    p = np.asarray(point, np.float64)
    a, b = v, np.roll(v, -1, axis=0)
    ab, ap = b - a, p - a
    t = np.clip(np.sum(ap * ab, 1) / np.maximum(np.sum(ab * ab, 1), 1e-12), 0.0, 1.0)
    edge = np.min(np.hypot(*(ap - t[:, None] * ab).T))
    crossing = (a[:, 0] > p[0]) != (b[:, 0] > p[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        col_at = a[:, 1] + (p[0] - a[:, 0]) * ab[:, 1] / ab[:, 0]
    inside = np.count_nonzero(crossing & (p[1] < col_at)) % 2 == 1
    return 0.0 if inside else float(edge)


def attribute_false_positives(fp, objects, near_cells):
    """Cells of the false positives `fp` (bool [H, W]) by what they lie near: each 8-connected
    blob goes to the ground-truth object nearest to its centre ("moving car", "standing
    pedestrian", ...: the object's `moving` flag and class) when that object is within
    `near_cells`, else to "no object". objects: one frame of `Shard.objects`."""
    comps, count = ndimage.label(fp, structure=np.ones((3, 3)))
    cells = {}
    if count == 0:
        return cells
    index = range(1, count + 1)
    sizes = ndimage.sum(fp, comps, index)
    for centre, size in zip(ndimage.center_of_mass(fp, comps, index), sizes):
        best, distance = None, np.inf
        for o in objects:
            d = polygon_distance(centre, o["footprint_cells"])
            if d < distance:
                best, distance = o, d
        key = "no object" if best is None or distance > near_cells else \
            f"{'moving' if best['moving'] else 'standing'} {best['class']}"
        cells[key] = cells.get(key, 0) + int(size)
    return cells


def _median(values):
    return float(np.median(values)) if len(values) else None


def summarize(frames):
    """The errors of a list of frame_errors() results: counts, the false positives by distance to
    the nearest moving-object cell (share of all false positives per bin) and median speeds."""
    fp_distance = np.concatenate([f["fp_distance"] for f in frames]) if frames else np.zeros(0)
    fp_speed = np.concatenate([f["fp_speed"] for f in frames]) if frames else np.zeros(0)
    fn_speed = np.concatenate([f["fn_speed"] for f in frames]) if frames else np.zeros(0)
    counts = np.bincount(np.digitize(fp_distance, DISTANCE_EDGES_CELLS, right=False),
                         minlength=len(DISTANCE_EDGES_CELLS) + 1)
    lows = (0.0,) + DISTANCE_EDGES_CELLS
    highs = DISTANCE_EDGES_CELLS + (None,)
    bins = [{"from_cells": lo, "to_cells": hi, "count": int(n),
             "share": float(n) / len(fp_distance) if len(fp_distance) else 0.0}
            for lo, hi, n in zip(lows, highs, counts)]
    false_positives = {"count": int(len(fp_distance)), "by_distance": bins,
                       "median_speed_mps": _median(fp_speed)}
    if frames and all(f.get("fp_near") is not None for f in frames):
        near = {}
        for f in frames:
            for key, n in f["fp_near"].items():
                near[key] = near.get(key, 0) + n
        false_positives["by_nearest_object"] = {
            key: {"cells": n, "share": n / len(fp_distance)} for key, n in
            sorted(near.items(), key=lambda kv: -kv[1])}
    return {"true_positives": sum(f["tp"] for f in frames),
            "false_positives": false_positives,
            "false_negatives": {"count": int(len(fn_speed)),
                                "median_speed_mps": _median(fn_speed)}}


def analyse(shards, cnn_predict_dynamic, frame_step=1, near_m=3.0):
    """Errors per scenario and method ("cnn" when cnn_predict_dynamic is given, "baseline") over
    every frame_step-th frame, and the frame with the most CNN false positives (for the picture).
    cnn_predict_dynamic(planes) -> bool [H, W]. False positives are attributed to ground-truth
    objects within near_m metres where the shards hold objects.json."""
    per = {}
    worst = None
    for shard in shards:
        scenario = shard.meta.get("scenario", "")
        methods = per.setdefault(scenario, {"cnn": [], "baseline": []})
        objects = shard.objects
        near_cells = near_m / shard.meta.get("cell_size_m", 1.0)
        for i in range(0, len(shard), frame_step):
            planes = np.asarray(shard.planes[i], np.float32)
            labels = np.asarray(shard.labels[i])
            extra = {"distance": truth_distance(labels)}  # one transform for both methods
            if objects is not None:
                extra.update(objects=objects[i], near_cells=near_cells)
            occupied = encoding.occupied_mask(planes)
            speed = np.hypot(planes[ch.VEL_X], planes[ch.VEL_Y])
            base = evaluate.baseline_scores(planes) >= evaluate.BASELINE_MAHALANOBIS_THRESHOLD
            methods["baseline"].append(frame_errors(base, labels, occupied, speed, **extra))
            if cnn_predict_dynamic is None:
                continue
            pred = cnn_predict_dynamic(planes)
            errors = frame_errors(pred, labels, occupied, speed, **extra)
            methods["cnn"].append(errors)
            if worst is None or len(errors["fp_distance"]) > worst["false_positives"]:
                worst = {"scenario": scenario, "recording": os.path.basename(shard.folder),
                         "frame": i, "false_positives": len(errors["fp_distance"]),
                         "occupied": occupied, "truth": (labels == ch.DYNAMIC) & occupied,
                         "pred": pred & occupied}
    report = {"per_scenario": {}, "overall": {}}
    for method in ("cnn", "baseline"):
        frames = [f for m in per.values() for f in m[method]]
        if frames:
            report["overall"][method] = summarize(frames)
            for scenario, m in sorted(per.items()):
                report["per_scenario"].setdefault(scenario, {})[method] = summarize(m[method])
    return report, worst


def table(report):
    """Plain-text table: false positives per distance bin (share) and median speeds."""
    bins = next(iter(report["overall"].values()))["false_positives"]["by_distance"]
    head = ["scope", "method", "TP", "FP", "FN"] + [bin_label(b) for b in bins] + [
        "FP v50", "FN v50"]
    rows = [head]
    scopes = [("(all)", report["overall"])] + sorted(report["per_scenario"].items())
    for scope, methods in scopes:
        for method, s in methods.items():
            fp, fn = s["false_positives"], s["false_negatives"]
            speed = [("-" if v is None else f"{v:.2f}")
                     for v in (fp["median_speed_mps"], fn["median_speed_mps"])]
            rows.append([scope, method, str(s["true_positives"]), str(fp["count"]),
                         str(fn["count"])] + [f"{100 * b['share']:.0f}%" for b in
                                              fp["by_distance"]] + speed)
    widths = [max(len(r[k]) for r in rows) for k in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    for scope, methods in scopes:
        for method, s in methods.items():
            near = s["false_positives"].get("by_nearest_object")
            if near:
                lines.append(f"{scope} {method} false positives near: " + ", ".join(
                    f"{key} {100 * v['share']:.0f}%" for key, v in near.items()))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", required=True)
    p.add_argument("--checkpoint", default="", help="omit to analyse the baseline alone")
    p.add_argument("--report", default="", help="evaluate's report.json: its cnn_threshold")
    p.add_argument("--threshold", type=float, default=None, help="CNN decision threshold")
    p.add_argument("--out", required=True)
    p.add_argument("--split", default="test")
    p.add_argument("--frame-step", type=int, default=1, help="every n-th frame of each recording")
    p.add_argument("--near-m", type=float, default=3.0,
                   help="a false-positive blob counts as near a ground-truth object this close")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = p.parse_args(argv)
    if args.frame_step < 1:
        p.error(f"--frame-step must be at least 1, got {args.frame_step}")
    threshold = args.threshold
    if threshold is None and args.report:
        with open(args.report, encoding="utf-8") as f:
            threshold = json.load(f).get("cnn_threshold")
    if args.checkpoint and threshold is None:
        p.error("--checkpoint needs the decision threshold: give --threshold or --report "
                "(dogtrain.evaluate's report.json)")
    predict = None
    if args.checkpoint:
        net, cfg = evaluate.load_net(args.checkpoint, args.device)

        def predict(planes):
            return evaluate.predict(net, cfg, planes, args.device)[0] >= threshold
    try:
        shards = data.open_split(args.data, args.split)
    except (OSError, ValueError) as e:
        p.error(f"--data: {e}")
    report, worst = analyse(shards, predict, args.frame_step, args.near_m)
    report.update({"split": args.split, "cnn_threshold": threshold,
                   "frame_step": args.frame_step, "near_m": args.near_m, "distance_unit": "cells",
                   "cell_size_m": shards[0].meta.get("cell_size_m")})
    os.makedirs(args.out, exist_ok=True)
    if worst is not None:
        report["pictured_frame"] = {k: worst[k] for k in
                                    ("scenario", "recording", "frame", "false_positives")}
        plots.error_map_figure(worst["occupied"], worst["truth"], worst["pred"],
                               os.path.join(args.out, "errors.png"),
                               f"{worst['recording']} frame {worst['frame']}: "
                               f"{worst['false_positives']} false positives")
    with open(os.path.join(args.out, "errors.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
    print(table(report))
    return report


if __name__ == "__main__":
    main()
