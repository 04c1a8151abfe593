"""Evaluation as in the thesis §5.1: only cells the DOG marks occupied count. ROC, AUC, accuracy,
precision, recall and F1 of the dynamic class; per-object heading errors."""
import math

import numpy as np


def roc_curve(scores, positives):
    """ROC over every distinct score. Returns (fpr, tpr, thresholds), thresholds descending;
    the curve starts at (0, 0) with threshold +inf."""
    scores = np.asarray(scores, dtype=np.float64).ravel()
    positives = np.asarray(positives, dtype=bool).ravel()
    order = np.argsort(-scores, kind="mergesort")
    s, y = scores[order], positives[order]
    distinct = np.r_[np.nonzero(np.diff(s))[0], s.size - 1] if s.size else np.array([], int)
    tps = np.cumsum(y)[distinct]
    fps = (distinct + 1) - tps
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    tpr = np.r_[0.0, tps / n_pos if n_pos else np.zeros_like(tps, dtype=float)]
    fpr = np.r_[0.0, fps / n_neg if n_neg else np.zeros_like(fps, dtype=float)]
    thresholds = np.r_[np.inf, s[distinct]]
    return fpr, tpr, thresholds


def auc(fpr, tpr):
    """Area under a ROC curve by the trapezoidal rule."""
    trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy >= 2 renamed it
    return float(trapezoid(tpr, fpr))


def confusion(pred_dynamic, true_dynamic):
    p, t = np.asarray(pred_dynamic, bool).ravel(), np.asarray(true_dynamic, bool).ravel()
    tp = int(np.sum(p & t))
    fp = int(np.sum(p & ~t))
    fn = int(np.sum(~p & t))
    tn = int(np.sum(~p & ~t))
    return tp, fp, fn, tn


def classification_metrics(pred_dynamic, true_dynamic):
    """accuracy, precision, recall, f1 of the dynamic class (0 where undefined)."""
    tp, fp, fn, tn = confusion(pred_dynamic, true_dynamic)
    total = tp + fp + fn + tn
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {"accuracy": (tp + tn) / total if total else 0.0, "precision": precision,
            "recall": recall, "f1": f1, "tp": tp, "fp": fp, "fn": fn, "tn": tn}


def best_threshold(scores, positives, metric="f1", candidates=None):
    """Threshold maximising `metric` (f1 or accuracy) over candidate thresholds."""
    scores = np.asarray(scores, dtype=np.float64).ravel()
    positives = np.asarray(positives, dtype=bool).ravel()
    if candidates is None:
        # 0.00 ... 1.00 as the decimals they name (linspace alone gives 0.9400000000000001).
        candidates = np.round(np.linspace(0.0, 1.0, 101), 2)
    best, best_t = -1.0, 0.5
    for t in candidates:
        value = classification_metrics(scores >= t, positives)[metric]
        if value > best:
            best, best_t = value, float(t)
    return best_t, best


def angle_difference(a, b):
    """Absolute angular difference in radians, in [0, pi]."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return np.abs(np.arctan2(np.sin(d), np.cos(d)))


def circular_mean(angles):
    """Mean direction in radians, (-pi, pi], of angles in radians: each angle counts once."""
    angles = np.asarray(angles)
    return math.atan2(np.sin(angles).mean(), np.cos(angles).mean())


def heading_error_stats(pred, truth):
    """Mean and standard deviation of |pred - truth| in degrees."""
    if len(pred) == 0:
        return {"mean_deg": math.nan, "std_deg": math.nan, "count": 0}
    d = np.degrees(angle_difference(pred, truth))
    return {"mean_deg": float(d.mean()), "std_deg": float(d.std()), "count": int(d.size)}
