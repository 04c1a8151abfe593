"""Tiny synthetic dataset shards (the layout of training/dogtrain/data.py) for pipeline tests."""
import json
import os

import numpy as np

from dogtrain import channels as ch


def make_frame(rng, rows, cols):
    planes = np.zeros((ch.NUM_CHANNELS, rows, cols), np.float32)
    planes[ch.FREE_MASS] = 0.8
    planes[ch.VAR_VX] = planes[ch.VAR_VY] = 4.0
    labels = np.zeros((rows, cols), np.uint8)
    heading = np.zeros((rows, cols), np.float32)
    for _ in range(3):  # moving boxes: occupied, converged velocity
        r, c = rng.integers(2, rows - 8), rng.integers(2, cols - 8)
        angle = rng.uniform(-np.pi, np.pi)
        sl = (slice(r, r + 5), slice(c, c + 5))
        planes[ch.OCC_MASS][sl], planes[ch.FREE_MASS][sl] = 0.9, 0.0
        planes[ch.VEL_X][sl], planes[ch.VEL_Y][sl] = 6 * np.cos(angle), 6 * np.sin(angle)
        planes[ch.VAR_VX][sl] = planes[ch.VAR_VY][sl] = 0.5
        labels[sl], heading[sl] = ch.DYNAMIC, angle
    for _ in range(3):  # static boxes
        r, c = rng.integers(2, rows - 8), rng.integers(2, cols - 8)
        sl = (slice(r, r + 4), slice(c, c + 6))
        free = labels[sl] != ch.DYNAMIC
        planes[ch.OCC_MASS][sl] = np.where(free, 0.9, planes[ch.OCC_MASS][sl])
        planes[ch.FREE_MASS][sl] = np.where(free, 0.0, planes[ch.FREE_MASS][sl])
        labels[sl] = np.where(free, ch.STATIC, labels[sl])
    return planes, labels, heading


def write_dataset(root, rows=64, cols=64, frames=6, seed=0):
    rng = np.random.default_rng(seed)
    recordings = []
    for split in ("train", "validation", "test"):
        name = f"{split}-demo"
        folder = os.path.join(root, name)
        os.makedirs(folder, exist_ok=True)
        planes, labels, heading = zip(*(make_frame(rng, rows, cols) for _ in range(frames)))
        planes = np.stack(planes)
        occ = planes[:, ch.OCC_MASS] + 0.5 * (1 - planes[:, ch.OCC_MASS] - planes[:, ch.FREE_MASS])
        np.save(os.path.join(folder, "planes.npy"), planes.astype(np.float16))
        np.save(os.path.join(folder, "labels.npy"), np.stack(labels))
        np.save(os.path.join(folder, "heading.npy"), np.stack(heading).astype(np.float16))
        np.save(os.path.join(folder, "occupied.npy"), (occ >= 0.7).astype(np.uint8))
        meta = {"name": name, "scenario": "demo", "seed": seed, "split": split, "frames": frames,
                "rows": rows, "cols": cols, "cell_size_m": 0.15}
        with open(os.path.join(folder, "meta.json"), "w", encoding="utf-8") as f:
            json.dump(meta, f)
        recordings.append({k: meta[k] for k in ("name", "split", "scenario", "seed", "frames")})
    with open(os.path.join(root, "manifest.json"), "w", encoding="utf-8") as f:
        json.dump({"recordings": recordings}, f)
