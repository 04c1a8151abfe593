import math
import tempfile
import unittest

import numpy as np

from dogtrain import channels as ch
from dogtrain import data, evaluate

import shards


class EvaluateHeadingCellsTest(unittest.TestCase):
    """The per-object headings use the cells the model calls dynamic at the decision threshold,
    as dogctl eval and the server's Orient do, not a fixed 0.5."""

    def test_heading_objects_follow_the_decision_threshold(self):
        with tempfile.TemporaryDirectory() as root:
            shards.write_dataset(root, frames=2)
            test = data.open_split(root, "test")

            def predictor(planes):  # P(dynamic) 0.7 on every cell, headings 0
                rows, cols = planes.shape[1:]
                return (np.full((rows, cols), 0.7, np.float32),
                        (np.zeros((rows, cols), np.float32), np.ones((rows, cols), np.float32)))

            truth_objects = sum(
                1 for shard in test for i in range(len(shard))
                for _ in evaluate.object_headings(np.asarray(shard.planes[i], np.float32),
                                                  np.asarray(shard.labels[i]),
                                                  np.asarray(shard.heading[i], np.float32),
                                                  np.asarray(shard.labels[i]) == ch.DYNAMIC,
                                                  None))
            self.assertGreater(truth_objects, 0)
            low = evaluate.merge(evaluate.collect(test, predictor, dynamic_threshold=0.5))
            high = evaluate.merge(evaluate.collect(test, predictor, dynamic_threshold=0.9))
            self.assertGreater(len(low["objects"]), 0)
            self.assertTrue(all("cnn" in o for o in low["objects"]))
            self.assertEqual(high["objects"], [])  # nothing is dynamic at 0.9

    def test_fast_objects_are_chosen_by_their_true_speed(self):
        # A 4 x 5 object the DOG shows at 6 m/s along +y; the truth lists it walking at 1.2 m/s.
        planes = np.zeros((ch.NUM_CHANNELS, 20, 20), np.float32)
        labels = np.zeros((20, 20), np.uint8)
        labels[5:9, 5:10] = ch.DYNAMIC
        planes[ch.VEL_Y][5:9, 5:10] = 6.0
        heading = np.where(labels == ch.DYNAMIC, np.pi / 2, 0).astype(np.float32)

        def listed(row, col, speed, moving=True):  # a 2 x 2-cell footprint centred at (row, col)
            return {"id": 1, "class": "pedestrian", "moving": moving, "speed_mps": speed,
                    "footprint_cells": [[row - 1, col - 1], [row - 1, col + 1], [row + 1, col + 1],
                                        [row + 1, col - 1]]}

        def fast_count(objects):
            found = evaluate.object_headings(planes, labels, heading, labels == ch.DYNAMIC, None,
                                             objects)
            self.assertEqual(evaluate.heading_report(found)["velocity"]["count"], 1)
            return evaluate.heading_report(found, 2.0, "truth_speed")["velocity"]["count"]

        far_car = listed(18.0, 18.0, 9.0)
        self.assertEqual(fast_count([listed(6.5, 7.0, 1.2), far_car]), 0)
        self.assertEqual(fast_count([listed(6.5, 7.0, 2.5), far_car]), 1)
        self.assertEqual(fast_count([listed(6.0, 7.0, 0.0, moving=False), far_car]), 1)
        self.assertEqual(fast_count(None), 0)  # a shard without objects.json has no fast objects

    def test_cnn_heading_is_the_circular_mean_of_the_cells_headings(self):
        # Three cells: one answers 0 rad with a long (sin, cos) output, two answer pi/2 with short
        # ones. Each cell's heading counts once, as in dogctl eval: the object points at
        # atan2(2/3, 1/3), not near 0 as the mean of the raw outputs would have it.
        planes = np.zeros((ch.NUM_CHANNELS, 4, 4), np.float32)
        labels = np.zeros((4, 4), np.uint8)
        labels[1, 1:4] = ch.DYNAMIC
        heading = np.where(labels == ch.DYNAMIC, np.pi / 4, 0).astype(np.float32)
        sin = np.zeros((4, 4), np.float32)
        cos = np.zeros((4, 4), np.float32)
        cos[1, 1], sin[1, 2], sin[1, 3] = 10.0, 0.1, 0.1  # 0, pi/2, pi/2
        found = evaluate.object_headings(planes, labels, heading, labels == ch.DYNAMIC,
                                         (sin, cos))
        self.assertEqual(len(found), 1)
        self.assertAlmostEqual(found[0]["cnn"], math.atan2(2.0, 1.0), places=5)


if __name__ == "__main__":
    unittest.main()
