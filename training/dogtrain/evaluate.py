"""Evaluation as in the thesis (§5.1, §5.2, §5.4), on DOG-occupied cells only: ROC and AUC,
accuracy/precision/recall/F1 of the dynamic class at a threshold chosen on validation, per
scenario family, for the CNN and the Nuss baseline side by side; per-object heading errors of the
CNN heads and of the mean-velocity method; rotation invariance over the 36 thesis angles.

    python3 -m dogtrain.evaluate --data DATASET --checkpoint RUN/checkpoint.pt --out REPORT_DIR
"""
import argparse
import json
import math
import os
from collections import defaultdict

import numpy as np
import torch
from scipy import ndimage

from . import augment, data, encoding, metrics, nets, plots
from . import channels as ch

BASELINE_MAHALANOBIS_THRESHOLD = 3.0


def baseline_scores(planes):
    """The Nuss decision's score per cell: the Mahalanobis distance m of the mean velocity."""
    return encoding.mahalanobis_distance(planes[ch.VEL_X], planes[ch.VEL_Y], planes[ch.VAR_VX],
                                         planes[ch.VAR_VY], planes[ch.COV_VXY])


def load_net(checkpoint, device):
    state = torch.load(checkpoint, map_location="cpu")
    cfg = state["config"]
    net = nets.from_config(cfg)
    net.load_state_dict(state["model"])
    return net.to(device).eval(), cfg


@torch.no_grad()
def predict(net, cfg, planes, device):
    """Dynamic probability [H, W] and (sin, cos) or None for one frame of raw planes."""
    x = encoding.encode(planes, cfg["encoding"], cfg["range_t"], not cfg["no_discretize"])
    rows, cols = x.shape[1:]
    x = encoding.pad_encoded(x, 32, encoding.padding_value(cfg["encoding"], cfg["range_t"],
                                                           not cfg["no_discretize"]))
    out = net(torch.from_numpy(x)[None].to(device))
    prob = torch.softmax(out["score"], 1)[0, 1, :rows, :cols].float().cpu().numpy()
    if "sin" in out:
        return prob, (out["sin"][0, 0, :rows, :cols].float().cpu().numpy(),
                      out["cos"][0, 0, :rows, :cols].float().cpu().numpy())
    return prob, None


def moving_centres(objects):
    """[(row, col, speed m/s)] of the moving objects of `objects` (a frame of Shard.objects):
    each footprint's centre in cell coordinates and its true speed; [] for None."""
    return [(*np.mean(np.asarray(o["footprint_cells"], np.float64), axis=0), o["speed_mps"])
            for o in objects or () if o["moving"]]


def nearest_speed(centres, row, col):
    """The speed of the entry of `centres` (moving_centres) nearest cell coordinates (row, col);
    NaN when there is none."""
    best, speed = math.inf, math.nan
    for r, c, v in centres:
        d = math.hypot(r - row, c - col)
        if d < best:
            best, speed = d, v
    return speed


def object_headings(planes, labels, heading, pred_dynamic, sincos, objects=None):
    """Per ground-truth object (8-connected component of dynamic cells): ground truth, CNN and
    mean-velocity headings over the object's cells the model calls dynamic, the DOG speed there
    ("speed") and the true speed ("truth_speed": that of the moving object of `objects`, the
    frame's listed objects, nearest the component's centroid; NaN without objects)."""
    comps, count = ndimage.label(labels == ch.DYNAMIC, structure=np.ones((3, 3)))
    centres = moving_centres(objects)
    centroids = ndimage.center_of_mass(comps > 0, comps, range(1, count + 1))  # (row, col) each
    rows = []
    for k in range(1, count + 1):
        cells = (comps == k) & pred_dynamic
        if cells.sum() < 3:
            continue
        gt = metrics.circular_mean(heading[cells])
        vx, vy = planes[ch.VEL_X][cells].mean(), planes[ch.VEL_Y][cells].mean()
        row = {"truth": gt, "velocity": math.atan2(vy, vx), "speed": math.hypot(vx, vy),
               "truth_speed": nearest_speed(centres, *centroids[k - 1])}
        if sincos is not None:
            # Each cell's heading first, as the server's Orient answers it, then their circular
            # mean: every cell counts once, whatever the length of its (sin, cos) output
            # (core/eval's ObjectHeadings does the same).
            row["cnn"] = metrics.circular_mean(np.arctan2(sincos[0][cells], sincos[1][cells]))
        rows.append(row)
    return rows


def collect(shards, predictor, rotation=0.0, frame_step=1, dynamic_threshold=0.5,
            headings=True):
    """Scores and truths over occupied cells, per scenario, of every `frame_step`-th frame; with
    `headings`, the objects' headings over the cells the model calls dynamic at
    `dynamic_threshold` (the decision threshold, as `dogctl eval` and the server's Orient do)."""
    out = defaultdict(lambda: {"cnn": [], "base": [], "truth": [], "objects": []})
    for shard in shards:
        scenario = shard.meta.get("scenario", "")
        listed = shard.objects if not rotation else None  # listed unrotated
        for i in range(0, len(shard), frame_step):
            planes = np.asarray(shard.planes[i], np.float32)
            labels, heading = np.asarray(shard.labels[i]), np.asarray(shard.heading[i], np.float32)
            if rotation:
                planes, labels, heading = augment.rotate_frame(planes, labels, heading, rotation)
            occ = encoding.occupied_mask(planes)
            entry = out[scenario]
            entry["truth"].append((labels == ch.DYNAMIC)[occ])
            entry["base"].append(baseline_scores(planes)[occ])
            if predictor is not None:
                prob, sincos = predictor(planes)
                entry["cnn"].append(prob[occ])
            if predictor is not None and headings:
                entry["objects"] += object_headings(
                    planes, labels, heading, (prob >= dynamic_threshold) & occ, sincos,
                    listed[i] if listed else None)
    return {k: {n: (np.concatenate(v) if n != "objects" and v else v) for n, v in e.items()}
            for k, e in out.items()}


def merge(per_scenario):
    keys = ("cnn", "base", "truth")
    merged = {k: np.concatenate([e[k] for e in per_scenario.values() if len(e[k])])
              for k in keys if any(len(e[k]) for e in per_scenario.values())}
    merged["objects"] = [o for e in per_scenario.values() for o in e["objects"]]
    return merged


def heading_report(objects, min_speed=0.0, speed="speed"):
    """Heading errors of the objects whose `speed` ("speed": the DOG's, "truth_speed": the true
    one) is above min_speed (m/s)."""
    sel = [o for o in objects if o[speed] > min_speed]
    rep = {"velocity": metrics.heading_error_stats([o["velocity"] for o in sel],
                                                   [o["truth"] for o in sel])}
    if sel and "cnn" in sel[0]:
        rep["cnn"] = metrics.heading_error_stats([o["cnn"] for o in sel], [o["truth"] for o in sel])
    return rep


def roc_points(fpr, tpr, count=200):
    """At most `count` (fpr, tpr) points of a ROC curve, always keeping its ends: enough to
    redraw it in a report without storing a point per cell."""
    if len(fpr) <= count:
        keep = np.arange(len(fpr))
    else:
        keep = np.unique(np.r_[np.linspace(0, len(fpr) - 1, count).astype(int), len(fpr) - 1])
    return [[round(float(fpr[i]), 6), round(float(tpr[i]), 6)] for i in keep]


def decision_report(scores, truth, threshold):
    """Accuracy, precision, recall, F1 and counts of `scores >= threshold`, and the AUC."""
    fpr, tpr, _ = metrics.roc_curve(scores, truth)
    return {**metrics.classification_metrics(scores >= threshold, truth),
            "auc": metrics.auc(fpr, tpr)}


def scores_report(entry, cnn_threshold, base_threshold):
    rep = {"occupied_cells": int(entry["truth"].size),
           "dynamic_cells": int(entry["truth"].sum()),
           "baseline": decision_report(entry["base"], entry["truth"], base_threshold)}
    if "cnn" in entry and len(entry["cnn"]):
        rep["cnn"] = decision_report(entry["cnn"], entry["truth"], cnn_threshold)
    return rep


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", required=True)
    p.add_argument("--checkpoint", default="", help="omit to evaluate the baseline alone")
    p.add_argument("--out", required=True)
    p.add_argument("--split", default="test")
    p.add_argument("--val-split", default="validation", help="split the threshold is chosen on")
    p.add_argument("--threshold", type=float, default=None,
                   help="CNN decision threshold (default: chosen on the validation split)")
    p.add_argument("--rotations", action="store_true", help="also evaluate 36 rotations")
    p.add_argument("--rotation-frame-step", type=int, default=5,
                   help="rotation invariance on every n-th test frame (36 passes over the split)")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = p.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    predictor, cfg = None, None
    if args.checkpoint:
        net, cfg = load_net(args.checkpoint, args.device)
        predictor = lambda planes: predict(net, cfg, planes, args.device)  # noqa: E731
    threshold, base_threshold = args.threshold, BASELINE_MAHALANOBIS_THRESHOLD
    if threshold is None and predictor is not None:
        val = merge(collect(data.open_split(args.data, args.val_split), predictor))
        threshold, _ = metrics.best_threshold(val["cnn"], val["truth"])
    per = collect(data.open_split(args.data, args.split), predictor,
                  dynamic_threshold=threshold if threshold is not None else 0.5)
    overall = merge(per)
    report = {"split": args.split, "cnn_threshold": threshold,
              "baseline_mahalanobis_threshold": base_threshold,
              "occupancy_threshold": ch.DEFAULT_OCCUPANCY_THRESHOLD,
              "overall": scores_report(overall, threshold, base_threshold),
              "per_scenario": {k: scores_report(e, threshold, base_threshold)
                               for k, e in sorted(per.items())}}
    if predictor is not None:
        report["headings"] = {"all": heading_report(overall["objects"]),
                              "faster_than_2mps": heading_report(overall["objects"], 2.0,
                                                                 "truth_speed")}
    curves = []
    if predictor is not None:
        fpr, tpr, _ = metrics.roc_curve(overall["cnn"], overall["truth"])
        curves.append((cfg["arch"], fpr, tpr, metrics.auc(fpr, tpr)))
    fpr, tpr, _ = metrics.roc_curve(overall["base"], overall["truth"])
    curves.append(("Nuss baseline", fpr, tpr, metrics.auc(fpr, tpr)))
    plots.roc_figure(curves, os.path.join(args.out, "roc.png"))
    report["roc"] = {("cnn" if label != "Nuss baseline" else "baseline"): roc_points(fpr, tpr)
                     for label, fpr, tpr, _ in curves}
    if args.rotations and predictor is not None:
        shards = data.open_split(args.data, args.split)
        rot = []
        for angle in augment.rotation_angles():
            m = merge(collect(shards, predictor, angle, args.rotation_frame_step))
            print(f"rotation {math.degrees(angle):.0f} deg done", flush=True)
            r = metrics.classification_metrics(m["cnn"] >= threshold, m["truth"])
            rot.append({"angle_deg": round(math.degrees(angle)), **r})
        accs = [r["accuracy"] for r in rot]
        plots.rotation_figure(rot, os.path.join(args.out, "rotation.png"))
        report["rotation"] = {"per_angle": rot, "accuracy_range_pp": 100 * (max(accs) - min(accs)),
                              "frame_step": args.rotation_frame_step}
    with open(os.path.join(args.out, "report.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
    print(json.dumps({"overall": report["overall"], "cnn_threshold": threshold,
                      "headings": report.get("headings")}, indent=1))
    return report


if __name__ == "__main__":
    main()
