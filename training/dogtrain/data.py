"""Dataset shards written by `dogctl dataset` and the PyTorch dataset that reads them
memory-mapped.

A dataset directory holds `manifest.json` (see `load_manifest`) and one folder per recording:
  planes.npy   float16 [N, 7, H, W]  raw DOG channels (dogtrain.channels order)
  labels.npy   uint8   [N, H, W]     ground-truth CellClass per cell
  heading.npy  float16 [N, H, W]     ground-truth heading of dynamic cells (radians), 0 elsewhere
  occupied.npy uint8   [N, H, W]     1 where BetP(O) >= the dataset's occupancy threshold
  meta.json    recording name, scenario, seed, split, frames, rows, cols, cell_size_m
  objects.json optional: the ground-truth objects per frame (`Shard.objects`)
Splits come from the simulator's manifest: by scenario and seed, never by frames.
"""
import json
import os
import random

import numpy as np
import torch
from torch.utils.data import Dataset

from . import augment, encoding
from . import channels as ch


def load_manifest(root):
    with open(os.path.join(root, "manifest.json"), encoding="utf-8") as f:
        manifest = json.load(f)
    if "recordings" not in manifest:
        raise ValueError(f"{root}/manifest.json: expected a 'recordings' list")
    return manifest


class Shard:
    """One recording's arrays, memory-mapped (read-only)."""

    def __init__(self, folder):
        self.folder = folder
        with open(os.path.join(folder, "meta.json"), encoding="utf-8") as f:
            self.meta = json.load(f)
        self.planes = np.load(os.path.join(folder, "planes.npy"), mmap_mode="r")
        self.labels = np.load(os.path.join(folder, "labels.npy"), mmap_mode="r")
        self.heading = np.load(os.path.join(folder, "heading.npy"), mmap_mode="r")
        self.occupied = np.load(os.path.join(folder, "occupied.npy"), mmap_mode="r")
        n = self.planes.shape[0]
        for name, arr in (("labels", self.labels), ("heading", self.heading),
                          ("occupied", self.occupied)):
            if arr.shape[0] != n or arr.shape[1:] != self.planes.shape[2:]:
                raise ValueError(f"{folder}/{name}.npy: expected shape {(n,) + self.planes.shape[2:]},"
                                 f" got {arr.shape}")

    def __len__(self):
        return self.planes.shape[0]

    @property
    def objects(self):
        """The ground-truth objects per frame from objects.json (dogctl dataset), or None when the
        shard has none: a list of frames, each a list of {id, class, moving, speed_mps,
        footprint_cells: [[row, col], ...]} (cell (r, c) centred at (r, c))."""
        if not hasattr(self, "_objects"):
            path = os.path.join(self.folder, "objects.json")
            self._objects = None
            if os.path.exists(path):
                with open(path, encoding="utf-8") as f:
                    frames = json.load(f)["frames"]
                if len(frames) != len(self):
                    raise ValueError(f"{path}: {len(frames)} frames, expected {len(self)}")
                self._objects = [fr["objects"] for fr in frames]
        return self._objects


def open_split(root, split):
    manifest = load_manifest(root)
    shards = [Shard(os.path.join(root, r["name"])) for r in manifest["recordings"]
              if r["split"] == split]
    if not shards:
        raise ValueError(f"{root}: no recording in split {split!r}")
    return shards


def open_splits(roots, splits):
    """The shards of `splits` over several dataset directories (each may lack some splits, but
    every split must exist somewhere)."""
    shards = []
    for split in splits:
        found = [Shard(os.path.join(root, r["name"])) for root in roots
                 for r in load_manifest(root)["recordings"] if r["split"] == split]
        if not found:
            raise ValueError(f"{', '.join(roots)}: no recording in split {split!r}")
        shards += found
    return shards


class DogDataset(Dataset):
    """Frames of one split, encoded for the network, with optional augmentation.

    Each item: dict(input [3, h, w] float32, target [h, w] int64 (1 dynamic, 0 otherwise),
    heading [h, w] float32, dynamic [h, w] bool, occupied [h, w] bool, scenario str).
    `crop` (multiple of 32) takes a random window (training) — or the top-left-aligned padded
    full frame when None; `rotate` draws one of the 36 thesis angles per sample; `zoom` crops a
    centred window of that many cells and resizes it (nearest) to the full size (§3.1.4).
    """

    def __init__(self, shards, combination=2, range_t=20.0, discretize=True, crop=None,
                 rotate=False, zoom=None, seed=0):
        self.shards = shards
        self.index = [(s, i) for s, shard in enumerate(shards) for i in range(len(shard))]
        self.combination, self.range_t, self.discretize = combination, range_t, discretize
        self.crop, self.rotate, self.zoom = crop, rotate, zoom
        self.seed = seed
        self.angles = augment.rotation_angles()
        self.padding = encoding.padding_value(combination, range_t, discretize)

    def __len__(self):
        return len(self.index)

    def _rng(self, item):
        return random.Random(hash((self.seed, item, torch.initial_seed())))

    def __getitem__(self, item):
        s, i = self.index[item]
        rng = self._rng(item)
        rows, cols = self.shards[s].labels.shape[1:]  # zoom keeps the frame size
        window = None
        if self.crop:
            h, w = min(self.crop, rows), min(self.crop, cols)
            window = (rng.randrange(0, rows - h + 1), rng.randrange(0, cols - w + 1), h, w)
        angle = rng.choice(self.angles) if self.rotate else None
        return self.sample(s, i, angle, window)

    def sample(self, s, i, angle=None, window=None):
        """Frame i of shard s, zoomed when the dataset zooms, rotated by `angle` (radians; None:
        not rotated) and cut to `window` = (row0, col0, rows, cols) (None: the whole frame)."""
        shard = self.shards[s]
        # Memory-mapped views: only the cells a crop or rotation reads are loaded and converted.
        planes, labels, heading = shard.planes[i], shard.labels[i], shard.heading[i]
        if self.zoom:
            planes, labels, heading = zoom_frame(planes, labels, heading, self.zoom)
        if angle is not None:
            planes, labels, heading = augment.rotate_frame(planes, labels, heading, angle,
                                                           window)
        elif window is not None:
            r0, c0, h, w = window
            sl = (slice(r0, r0 + h), slice(c0, c0 + w))
            planes, labels, heading = planes[(slice(None),) + sl], labels[sl], heading[sl]
        planes = np.asarray(planes, dtype=np.float32)
        labels = np.asarray(labels)
        heading = np.asarray(heading, dtype=np.float32)
        occupied = encoding.occupied_mask(planes)
        x = encoding.encode(planes, self.combination, self.range_t, self.discretize)
        x = encoding.pad_encoded(x, 32, self.padding)
        labels, heading, occupied = pad_to_stride(labels, heading, occupied, 32)
        dynamic = labels == ch.DYNAMIC
        return {"input": torch.from_numpy(np.ascontiguousarray(x)),
                "target": torch.from_numpy(dynamic.astype(np.int64)),
                "heading": torch.from_numpy(np.ascontiguousarray(heading)),
                "dynamic": torch.from_numpy(dynamic),
                "occupied": torch.from_numpy(np.ascontiguousarray(occupied)),
                "scenario": shard.meta.get("scenario", "")}


def pad_to_stride(labels, heading, occupied, stride):
    """Pads the targets bottom/right to a multiple of `stride`: padded cells are not dynamic and
    not occupied (the input is padded with the unknown-cell encoding, as the engine does)."""
    rows, cols = labels.shape
    pr, pc = (-rows) % stride, (-cols) % stride
    if pr == 0 and pc == 0:
        return labels, heading, occupied
    labels = np.pad(labels, ((0, pr), (0, pc)))
    heading = np.pad(heading, ((0, pr), (0, pc)))
    occupied = np.pad(occupied, ((0, pr), (0, pc)))
    return labels, heading, occupied


def zoom_frame(planes, labels, heading, crop):
    """Centre crop of `crop` cells resized back to the full size (nearest neighbour)."""
    _, rows, cols = planes.shape
    r0, c0 = (rows - crop) // 2, (cols - crop) // 2
    rr = r0 + (np.arange(rows) * crop // rows)
    cc = c0 + (np.arange(cols) * crop // cols)
    return planes[:, rr][:, :, cc], labels[rr][:, cc], heading[rr][:, cc]

