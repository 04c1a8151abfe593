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


if __name__ == "__main__":
    unittest.main()
