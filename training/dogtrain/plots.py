"""PNG figures: learning curves and ROC curves (matplotlib, headless)."""
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402


def learning_curve(history, path, title=""):
    if not history:
        return
    it = [h["iter"] for h in history]
    fig, ax1 = plt.subplots(figsize=(7, 4.3), dpi=100)
    ax1.plot(it, [h["loss"] for h in history], color="tab:red", label="loss")
    ax1.set_xlabel("iteration")
    ax1.set_ylabel("loss", color="tab:red")
    ax2 = ax1.twinx()
    for key, color in (("accuracy", "tab:blue"), ("precision", "tab:green"),
                       ("recall", "tab:orange")):
        ax2.plot(it, [h[key] for h in history], color=color, label=key)
    ax2.set_ylim(0, 1)
    ax2.set_ylabel("on occupied cells")
    lines = ax1.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    fig.legend(lines, [line.get_label() for line in lines], loc="lower center", ncol=4,
               frameon=False)
    ax1.set_title(title or "learning curve")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path)
    plt.close(fig)


def roc_figure(curves, path, title="ROC on occupied cells"):
    """curves: list of (label, fpr, tpr, auc)."""
    fig, ax = plt.subplots(figsize=(5, 5), dpi=100)
    for label, fpr, tpr, auc in curves:
        ax.plot(fpr, tpr, label=f"{label} (AUC {auc:.4f})")
    ax.plot([0, 1], [0, 1], color="grey", linestyle=":", linewidth=0.8)
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def rotation_figure(per_angle, path, title="accuracy over rotations of the test frames"):
    """per_angle: list of dicts with angle_deg and accuracy (thesis Figure 5.32)."""
    fig, ax = plt.subplots(figsize=(7, 3.5), dpi=100)
    angles = [r["angle_deg"] for r in per_angle]
    ax.plot(angles, [100 * r["accuracy"] for r in per_angle], marker="o", markersize=3)
    ax.set_xlabel("rotation of the test frame (degrees)")
    ax.set_ylabel("accuracy on occupied cells (%)")
    ax.set_xticks(range(0, 360, 30))
    ax.grid(alpha=0.3)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def error_map_figure(occupied, truth, pred, path, title="", margin=10):
    """One frame's decisions on occupied cells: grey occupied, green true positive, red false
    positive, blue false negative (bool arrays [H, W], row 0 at the top), cropped to the occupied
    cells' bounding box plus `margin` cells; the axes count cells of the whole grid."""
    rows, cols = np.nonzero(occupied)
    (r0, c0), (r1, c1) = (0, 0), occupied.shape
    if rows.size:
        r0, c0 = max(int(rows.min()) - margin, 0), max(int(cols.min()) - margin, 0)
        r1, c1 = min(int(rows.max()) + margin + 1, r1), min(int(cols.max()) + margin + 1, c1)
    occupied, truth, pred = (a[r0:r1, c0:c1] for a in (occupied, truth, pred))
    image = np.ones(occupied.shape + (3,), np.float32)
    image[occupied] = (0.75, 0.75, 0.75)
    image[truth & pred] = (0.1, 0.65, 0.1)
    image[pred & ~truth] = (0.85, 0.1, 0.1)
    image[truth & ~pred] = (0.1, 0.3, 0.9)
    height, width = occupied.shape
    fig, ax = plt.subplots(figsize=(9, min(max(2.0, 7.5 * height / max(width, 1)), 9) + 1.4),
                           dpi=100)
    ax.imshow(image, interpolation="nearest", extent=(c0 - 0.5, c1 - 0.5, r1 - 0.5, r0 - 0.5))
    ax.set_xlabel("column (cells)")
    ax.set_ylabel("row (cells)")
    handles = [Patch(color=c, label=t) for c, t in (
        ((0.75, 0.75, 0.75), "occupied"), ((0.1, 0.65, 0.1), "true positive"),
        ((0.85, 0.1, 0.1), "false positive"), ((0.1, 0.3, 0.9), "false negative"))]
    fig.legend(handles=handles, loc="lower center", ncol=4, frameon=False)
    ax.set_title(title)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path)
    plt.close(fig)


def separability_figure(samples, path, classes=None):
    """Per object class (a row): histograms of the normalised speed and, where the samples carry
    it, of the model's probability, for standing and for moving objects (dogtrain.separability's
    samples: {class: [{"moving", "normalized_speed", "probability"?}, ...]})."""
    classes = [c for c in (classes or sorted(samples)) if c in samples]
    with_model = any("probability" in s for c in classes for s in samples[c])
    panels = 2 if with_model else 1
    rows = max(len(classes), 1)
    fig, axes = plt.subplots(rows, panels, figsize=(4.5 * panels, 2.6 * rows + 0.6), dpi=100,
                             squeeze=False)
    for row, cls in enumerate(classes):
        for col, (key, label, bins) in enumerate(
                [("normalized_speed", "normalised speed |v / σ| (≥ 3 in the last bin)",
                  np.linspace(0, 3, 31)),
                 ("probability", "model: dynamic probability", np.linspace(0, 1, 26))][:panels]):
            ax = axes[row][col]
            for moving, colour, name in ((False, "tab:blue", "standing"),
                                         (True, "tab:red", "moving")):
                values = [s[key] for s in samples[cls] if s["moving"] == moving and key in s]
                if values:
                    ax.hist(np.clip(values, bins[0], bins[-1]), bins=bins, density=True,
                            alpha=0.5, color=colour, label=f"{name} ({len(values)})")
            ax.set_title(f"{cls}: {label}", fontsize=10)
            ax.set_yticks([])
            ax.legend(fontsize=8, frameon=False)
    fig.suptitle("one sample per object and frame: median over its occupied cells", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
