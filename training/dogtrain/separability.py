"""How well one DOG frame tells standing objects from moving ones of the same class, and how well
a model does: an upper-bound check for the false positives that `dogtrain.error_analysis` puts on
standing objects.

For every ground-truth object of every `--frame-step`-th frame (objects.json of `dogctl
dataset`), the occupied cells whose centres lie in its footprint or within `--margin-m` of it
give one sample: the DOG's statistics over those cells (FEATURES) and, with a model, the median of
its dynamic probability. Per object class with both standing and moving samples:
  - each statistic's AUC for "moving" (above 0.5: larger on moving objects; below: smaller);
  - the AUC of a logistic regression on all statistics (their logarithms), cross-validated in
    folds grouped by object, so that no object is in both the fitted and the scored part; the
    folds' AUCs are averaged;
  - the model's AUC from its median probability (no fitting).
The labels are the simulator's `moving` flags (speed >= the truth's dynamic speed). Writes
`separability.json` and `separability.png` (per class, the normalised speed's and the model's
probability's histograms, standing against moving) to DIR and prints a table.

    python3 -m dogtrain.separability --data DATASET (--checkpoint RUN/checkpoint.pt |
        --model MODELS/NAME/VERSION/model.onnx) --out DIR [--split test] [--frame-step 1]
"""
import argparse
import json
import os

import numpy as np
import torch
from matplotlib.path import Path

from . import channels as ch
from . import data, encoding, evaluate, metrics, plots

# Per-object statistics of the DOG over the object's occupied cells (medians unless named).
FEATURES = ("normalized_speed",      # |(v_x / sigma_x, v_y / sigma_y)|, what encoding 2 carries
            "mahalanobis",           # sqrt(v^T Sigma^-1 v), the Nuss baseline's score
            "speed",                 # |v|, m/s
            "mean_velocity_speed",   # |mean of v over the cells|, m/s
            "velocity_variance",     # sigma_x^2 + sigma_y^2, (m/s)^2
            "occupancy_mass",        # m(O)
            "cells")                 # how many occupied cells (a count, not a median)
LOG_FLOOR = 1e-3  # the regression takes log(max(x, LOG_FLOOR)) of every statistic


def object_window(footprint, shape, margin_cells):
    """The cells whose centre (r, c) lies inside the polygon footprint [[row, col], ...] or within
    margin_cells of its edges, on a grid of `shape`: (rows slice, cols slice, bool mask of that
    window), or None when no cell of the grid is that close."""
    poly = np.asarray(footprint, np.float64)
    lo = np.maximum(np.floor(poly.min(0) - margin_cells), 0).astype(int)
    hi = np.minimum(np.ceil(poly.max(0) + margin_cells) + 1, shape).astype(int)
    if (hi <= lo).any():
        return None
    rr, cc = np.mgrid[lo[0]:hi[0], lo[1]:hi[1]]
    p = np.c_[rr.ravel(), cc.ravel()].astype(np.float64)
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(((p[:, None, :] - a) * ab).sum(2) / np.maximum((ab * ab).sum(1), 1e-12), 0, 1)
    edge = np.hypot(*np.moveaxis(p[:, None, :] - a - t[..., None] * ab, 2, 0)).min(1)
    near = Path(poly).contains_points(p) | (edge <= margin_cells)
    return slice(lo[0], hi[0]), slice(lo[1], hi[1]), near.reshape(rr.shape)


def frame_features(planes):
    """Per-cell arrays [H, W] of the statistics FEATURES summarises, for one frame of raw planes."""
    vx, vy = planes[ch.VEL_X], planes[ch.VEL_Y]
    var_x, var_y = planes[ch.VAR_VX], planes[ch.VAR_VY]
    return {"normalized_speed": np.hypot(encoding.normalized(vx, var_x),
                                         encoding.normalized(vy, var_y)),
            "mahalanobis": evaluate.baseline_scores(planes), "speed": np.hypot(vx, vy),
            "velocity_variance": var_x + var_y, "occupancy_mass": planes[ch.OCC_MASS],
            "vx": vx, "vy": vy}


def collect(shards, probability=None, frame_step=1, margin_m=0.3):
    """Samples {class: [{"group", "moving", FEATURES..., "probability"?}]}, one per object and
    frame with at least one occupied cell. probability(planes) -> float [H, W] or None."""
    samples = {}
    for shard in shards:
        objects = shard.objects
        if objects is None:
            raise ValueError(f"{shard.folder}: no objects.json (write the shards with dogctl "
                             f"dataset)")
        margin_cells = margin_m / shard.meta.get("cell_size_m", 1.0)
        name = os.path.basename(shard.folder)
        for i in range(0, len(shard), frame_step):
            planes = np.asarray(shard.planes[i], np.float32)
            occupied = encoding.occupied_mask(planes)
            cell = frame_features(planes)
            prob = probability(planes) if probability is not None else None
            for o in objects[i]:
                window = object_window(o["footprint_cells"], occupied.shape, margin_cells)
                if window is None:
                    continue
                rows, cols, near = window
                cells = near & occupied[rows, cols]  # indexes the window, not the whole frame
                n = int(cells.sum())
                if n == 0:
                    continue
                at = {k: v[rows, cols][cells] for k, v in cell.items()}
                s = {"group": f"{name}/{o['id']}", "moving": bool(o["moving"]), "cells": n,
                     "mean_velocity_speed": float(np.hypot(at["vx"].mean(), at["vy"].mean()))}
                for key in ("normalized_speed", "mahalanobis", "speed", "velocity_variance",
                            "occupancy_mass"):
                    s[key] = float(np.median(at[key]))
                if prob is not None:
                    s["probability"] = float(np.median(prob[rows, cols][cells]))
                samples.setdefault(o["class"], []).append(s)
    return samples


def auc_of(scores, positives):
    fpr, tpr, _ = metrics.roc_curve(scores, positives)
    return metrics.auc(fpr, tpr)


def grouped_folds(groups, moving, k, seed=0):
    """Fold index per sample: the standing objects and the moving objects are each dealt in
    turn to k folds after a seeded shuffle, so that every fold holds both kinds when each kind
    has at least k objects, and all samples of one object share a fold."""
    fold = np.zeros(len(groups), int)
    rng = np.random.default_rng(seed)
    for kind in (False, True):
        names = sorted({g for g, m in zip(groups, moving) if m == kind})
        rng.shuffle(names)
        where = {g: j % k for j, g in enumerate(names)}
        for j, (g, m) in enumerate(zip(groups, moving)):
            if m == kind:
                fold[j] = where[g]
    return fold


def fit_logistic(x, y, l2=1e-2, iterations=50):
    """Weights [d + 1] (the last one the intercept) of an L2-regularised logistic regression, by
    Newton's method. x: [n, d] (standardised), y: [n] in {0, 1}."""
    xb = np.c_[x, np.ones(len(x))]
    w = np.zeros(xb.shape[1])
    reg = np.full(xb.shape[1], l2)
    reg[-1] = 0.0
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-np.clip(xb @ w, -30, 30)))
        grad = xb.T @ (p - y) + reg * w
        hess = (xb * (p * (1 - p))[:, None]).T @ xb + np.diag(reg + 1e-9)
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return w


def regression_auc(x, y, groups, k=4, seed=0):
    """Mean over the grouped folds of the held-out AUC of a logistic regression fitted on the
    other folds, and the number of folds scored (those with both kinds)."""
    fold = grouped_folds(groups, y.astype(bool), k, seed)
    aucs = []
    for f in range(k):
        test, fit = fold == f, fold != f
        if len(set(y[test])) < 2 or len(set(y[fit])) < 2:
            continue
        mu, sd = x[fit].mean(0), x[fit].std(0) + 1e-9
        w = fit_logistic((x[fit] - mu) / sd, y[fit])
        scores = np.c_[(x[test] - mu) / sd, np.ones(test.sum())] @ w
        aucs.append(auc_of(scores, y[test].astype(bool)))
    return (float(np.mean(aucs)) if aucs else None), len(aucs)


def summarize(samples, folds=4, seed=0):
    """Per class with both standing and moving samples: counts, each statistic's AUC, the
    cross-validated regression's AUC and, where the samples carry one, the model's AUC."""
    report = {}
    for cls, rows in sorted(samples.items()):
        moving = np.array([r["moving"] for r in rows])
        if moving.all() or not moving.any():
            continue
        groups = [r["group"] for r in rows]
        entry = {"samples": {"standing": int((~moving).sum()), "moving": int(moving.sum())},
                 "objects": {kind: len({g for g, m in zip(groups, moving) if m == flag})
                             for kind, flag in (("standing", False), ("moving", True))},
                 "feature_auc": {f: auc_of([r[f] for r in rows], moving) for f in FEATURES}}
        x = np.log(np.maximum(np.array([[r[f] for f in FEATURES] for r in rows]), LOG_FLOOR))
        entry["regression_auc"], entry["regression_folds"] = regression_auc(
            x, moving.astype(float), groups, folds, seed)
        if all("probability" in r for r in rows):
            entry["model_auc"] = auc_of([r["probability"] for r in rows], moving)
        report[cls] = entry
    return report


def table(report):
    head = ["class", "standing", "moving", "regression", "model"] + list(FEATURES)
    rows = [head]
    for cls, e in report.items():
        reg = e["regression_auc"]
        rows.append([cls, f"{e['samples']['standing']} ({e['objects']['standing']})",
                     f"{e['samples']['moving']} ({e['objects']['moving']})",
                     "-" if reg is None else f"{reg:.3f}",
                     f"{e['model_auc']:.3f}" if "model_auc" in e else "-"] +
                    [f"{e['feature_auc'][f]:.3f}" for f in FEATURES])
    widths = [max(len(r[k]) for r in rows) for k in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", required=True)
    model = p.add_mutually_exclusive_group()
    model.add_argument("--checkpoint", default="", help="a dogtrain checkpoint")
    model.add_argument("--model", default="", help="an exported model.onnx")
    p.add_argument("--out", required=True)
    p.add_argument("--split", default="test")
    p.add_argument("--scenario", default="", help="only the recordings of this scenario family")
    p.add_argument("--frame-step", type=int, default=1, help="every n-th frame of each recording")
    p.add_argument("--margin-m", type=float, default=0.3,
                   help="cells this close to a footprint belong to the object (the truth's "
                        "footprint margin)")
    p.add_argument("--folds", type=int, default=4, help="cross-validation folds (by object)")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = p.parse_args(argv)
    if args.frame_step < 1:
        p.error(f"--frame-step must be at least 1, got {args.frame_step}")
    if args.folds < 2:
        p.error(f"--folds must be at least 2, got {args.folds}")
    if not args.margin_m >= 0:
        p.error(f"--margin-m must be >= 0, got {args.margin_m}")
    try:
        shards = data.open_split(args.data, args.split)
    except (OSError, ValueError) as e:
        p.error(f"--data: {e}")
    if args.scenario:
        shards = [s for s in shards if s.meta.get("scenario") == args.scenario]
        if not shards:
            p.error(f"--scenario: no recording of {args.scenario!r} in split {args.split!r}")
    probability = None
    net = None
    if args.model:
        from . import recalibrate  # needs onnx, only for exported models
        net, cfg = recalibrate.load_export(args.model, args.device)
    elif args.checkpoint:
        net, cfg = evaluate.load_net(args.checkpoint, args.device)
    if net is not None:
        def probability(planes):
            return evaluate.predict(net, cfg, planes, args.device)[0]
    try:
        samples = collect(shards, probability, args.frame_step, args.margin_m)
    except ValueError as e:
        p.error(f"--data: {e}")
    report = {"split": args.split, "scenario": args.scenario or None,
              "frame_step": args.frame_step, "margin_m": args.margin_m, "folds": args.folds,
              "model": args.model or args.checkpoint or None, "features": list(FEATURES),
              "classes": summarize(samples, args.folds)}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "separability.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
    plots.separability_figure(samples, os.path.join(args.out, "separability.png"),
                              list(report["classes"]))
    print("AUC for 'moving' among the objects of one class (samples (objects)):")
    print(table(report["classes"]))
    return report


if __name__ == "__main__":
    main()
