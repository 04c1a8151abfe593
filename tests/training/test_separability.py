import json
import os
import tempfile
import unittest

import numpy as np

from dogtrain import channels as ch
from dogtrain import separability


def square(r0, c0, size):
    """Footprint [[row, col], ...] of a size x size square with corner (r0, c0)."""
    return [[r0, c0], [r0, c0 + size], [r0 + size, c0 + size], [r0 + size, c0]]


def write_shard(root, frames=3, rows=40, cols=40):
    """One test recording: per frame two walking pedestrians (1.5 m/s, small variance) and two
    standing ones (0.2 m/s, large variance) of 4 x 4 cells, and one standing car (a class with no
    moving object)."""
    folder = os.path.join(root, "test-walk")
    os.makedirs(folder)
    planes = np.zeros((frames, ch.NUM_CHANNELS, rows, cols), np.float32)
    planes[:, ch.FREE_MASS] = 0.9
    objects = []
    for f in range(frames):
        frame = []
        for k, (r, c, moving) in enumerate([(2, 2, True), (2, 20, True), (20, 2, False),
                                            (20, 20, False), (32, 2, False)]):
            size = 3 if k < 4 else 6
            sl = (slice(r, r + size + 1), slice(c, c + size + 1))
            planes[f, ch.OCC_MASS][sl], planes[f, ch.FREE_MASS][sl] = 0.9, 0.0
            planes[f, ch.VEL_X][sl] = 1.5 if moving else 0.2
            planes[f, ch.VAR_VX][sl] = planes[f, ch.VAR_VY][sl] = 0.5 if moving else 4.0
            frame.append({"id": k + 1, "class": "pedestrian" if k < 4 else "car",
                          "moving": moving, "speed_mps": 1.5 if moving else 0.0,
                          "footprint_cells": square(r, c, size)})
        objects.append({"frame_index": f, "objects": frame})
    np.save(os.path.join(folder, "planes.npy"), planes.astype(np.float16))
    for name, dtype in (("labels", np.uint8), ("heading", np.float16), ("occupied", np.uint8)):
        np.save(os.path.join(folder, f"{name}.npy"), np.zeros((frames, rows, cols), dtype))
    with open(os.path.join(folder, "objects.json"), "w", encoding="utf-8") as f:
        json.dump({"frames": objects}, f)
    meta = {"name": "test-walk", "scenario": "walk", "seed": 1, "split": "test",
            "frames": frames, "rows": rows, "cols": cols, "cell_size_m": 0.15}
    with open(os.path.join(folder, "meta.json"), "w", encoding="utf-8") as f:
        json.dump(meta, f)
    with open(os.path.join(root, "manifest.json"), "w", encoding="utf-8") as f:
        json.dump({"recordings": [{k: meta[k] for k in ("name", "split", "scenario", "seed",
                                                         "frames")}]}, f)
    return folder


def object_cells(footprint, occupied, margin_cells):
    """bool [H, W]: the occupied cells of separability.object_window, on the whole grid."""
    mask = np.zeros(occupied.shape, bool)
    window = separability.object_window(footprint, occupied.shape, margin_cells)
    if window is not None:
        rows, cols, near = window
        mask[rows, cols] = near
    return mask & occupied


class ObjectCellsTest(unittest.TestCase):
    def test_footprint_and_margin_on_occupied_cells(self):
        occupied = np.ones((30, 30), bool)
        inside = object_cells(square(10, 10, 4), occupied, 0.0)
        self.assertEqual(int(inside.sum()), 25)  # centres 10..14 on both axes, edges included
        self.assertTrue(inside[10:15, 10:15].all())
        # One cell of margin: the 7 x 7 block without its four corners (sqrt(2) cells away).
        near = object_cells(square(10, 10, 4), occupied, 1.0)
        self.assertEqual(int(near.sum()), 45)
        self.assertFalse(near[9, 9])
        self.assertTrue(near[9, 12])
        occupied[12, 12] = False
        self.assertFalse(object_cells(square(10, 10, 4), occupied, 0.0)[12, 12])

    def test_a_footprint_off_the_grid_has_no_cells(self):
        occupied = np.ones((20, 20), bool)
        self.assertFalse(object_cells(square(30, 30, 4), occupied, 1.0).any())
        edge = object_cells(square(-2, -2, 4), occupied, 0.0)
        self.assertEqual(int(edge.sum()), 9)  # rows and columns 0..2


class RegressionTest(unittest.TestCase):
    def test_folds_keep_an_object_together_and_hold_both_kinds(self):
        groups = [f"g{j % 10}" for j in range(60)]
        moving = np.array([int(g[1:]) < 5 for g in groups])
        fold = separability.grouped_folds(groups, moving, 4)
        for g in set(groups):
            self.assertEqual(len({f for f, h in zip(fold, groups) if h == g}), 1)
        # 5 objects of each kind over 4 folds: every fold has at least one of each.
        for f in range(4):
            self.assertTrue(moving[fold == f].any())
            self.assertFalse(moving[fold == f].all())

    def test_held_out_auc_of_separable_and_of_random_features(self):
        rng = np.random.default_rng(3)
        groups = [f"o{j // 5}" for j in range(200)]  # 40 objects, 5 samples each
        y = np.array([float(int(g[1:]) % 2) for g in groups])
        noise = rng.normal(size=(200, 3))
        separable = noise.copy()
        separable[:, 0] = y * 4 + rng.normal(scale=0.1, size=200)
        auc, folds = separability.regression_auc(separable, y, groups)
        self.assertEqual(folds, 4)
        self.assertAlmostEqual(auc, 1.0)
        auc, _ = separability.regression_auc(noise, y, groups)
        self.assertGreater(auc, 0.25)
        self.assertLess(auc, 0.75)


class SeparabilityTest(unittest.TestCase):
    def test_statistics_and_model_auc_per_class(self):
        with tempfile.TemporaryDirectory() as root:
            write_shard(root)
            shards = separability.data.open_split(root, "test")
            # A stand-in model: the DOG's speed divided by 2 as the probability.
            samples = separability.collect(
                shards, lambda planes: np.clip(planes[ch.VEL_X] / 2, 0, 1), margin_m=0.0)
            self.assertEqual(len(samples["pedestrian"]), 12)  # 4 objects x 3 frames
            walker = next(s for s in samples["pedestrian"] if s["moving"])
            self.assertAlmostEqual(walker["speed"], 1.5, places=3)
            self.assertAlmostEqual(walker["normalized_speed"], 1.5 / np.sqrt(0.5), places=2)
            self.assertAlmostEqual(walker["velocity_variance"], 1.0, places=3)
            self.assertEqual(walker["cells"], 16)
            self.assertAlmostEqual(walker["probability"], 0.75, places=3)
            report = separability.summarize(samples, folds=2)
            self.assertEqual(set(report), {"pedestrian"})  # the car class has no moving object
            ped = report["pedestrian"]
            self.assertEqual(ped["samples"], {"standing": 6, "moving": 6})
            self.assertEqual(ped["objects"], {"standing": 2, "moving": 2})
            self.assertEqual(ped["feature_auc"]["speed"], 1.0)
            self.assertEqual(ped["feature_auc"]["velocity_variance"], 0.0)  # smaller on walkers
            self.assertEqual(ped["feature_auc"]["cells"], 0.5)  # equal sizes tell nothing
            self.assertEqual(ped["model_auc"], 1.0)
            self.assertEqual(ped["regression_auc"], 1.0)
            self.assertEqual(ped["regression_folds"], 2)

    def test_command_writes_the_report_and_refuses_shards_without_objects(self):
        with tempfile.TemporaryDirectory() as root:
            folder = write_shard(root)
            out = os.path.join(root, "out")
            separability.main(["--data", root, "--out", out, "--folds", "2"])
            with open(os.path.join(out, "separability.json"), encoding="utf-8") as f:
                saved = json.load(f)
            self.assertEqual(saved["features"], list(separability.FEATURES))
            self.assertNotIn("model_auc", saved["classes"]["pedestrian"])
            with open(os.path.join(out, "separability.png"), "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            with self.assertRaises(SystemExit):
                separability.main(["--data", root, "--out", out, "--scenario", "arterial"])
            os.remove(os.path.join(folder, "objects.json"))
            with self.assertRaises(SystemExit):
                separability.main(["--data", root, "--out", out])


if __name__ == "__main__":
    unittest.main()
