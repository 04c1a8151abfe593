import json
import os
import tempfile
import unittest

import numpy as np

from dogtrain import channels as ch
from dogtrain import error_analysis

import shards


def frame_with_object(rows=40, cols=60):
    """A 5 x 5 moving object at rows 10-14, columns 10-14; every cell occupied."""
    labels = np.full((rows, cols), ch.STATIC, np.uint8)
    labels[10:15, 10:15] = ch.DYNAMIC
    occupied = np.ones((rows, cols), bool)
    speed = np.zeros((rows, cols), np.float32)
    return labels, occupied, speed


class FrameErrorsTest(unittest.TestCase):
    def test_false_positives_are_binned_by_distance_to_the_object(self):
        labels, occupied, speed = frame_with_object()
        pred = labels == ch.DYNAMIC
        pred[10, 10] = False                # one false negative, inside the object
        pred[12, 16] = True                 # 2 cells right of the object's edge (column 14)
        pred[12, 40] = True                 # 26 cells away
        pred[35, 55] = True                 # sqrt(21² + 41²) ≈ 46.1 cells away
        speed[12, 16], speed[12, 40], speed[35, 55] = 1.0, 3.0, 5.0
        speed[10, 10] = 0.4
        occupied[0, 0] = False
        pred[0, 0] = True                   # not occupied: not counted
        summary = error_analysis.summarize([error_analysis.frame_errors(pred, labels, occupied,
                                                                        speed)])
        self.assertEqual(summary["true_positives"], 24)
        fp = summary["false_positives"]
        self.assertEqual(fp["count"], 3)
        by_bin = {(b["from_cells"], b["to_cells"]): b["count"] for b in fp["by_distance"]}
        self.assertEqual(by_bin[(1.5, 3.0)], 1)
        self.assertEqual(by_bin[(20.0, 50.0)], 2)
        self.assertEqual(sum(by_bin.values()), 3)
        self.assertAlmostEqual(sum(b["share"] for b in fp["by_distance"]), 1.0)
        self.assertAlmostEqual(fp["median_speed_mps"], 3.0)
        self.assertEqual(summary["false_negatives"], {"count": 1, "median_speed_mps":
                                                      np.float32(0.4).item()})

    def test_a_frame_without_moving_objects_puts_false_positives_in_the_open_bin(self):
        labels, occupied, speed = frame_with_object()
        labels[labels == ch.DYNAMIC] = ch.STATIC
        pred = np.zeros_like(occupied)
        pred[5, 5] = True
        summary = error_analysis.summarize([error_analysis.frame_errors(pred, labels, occupied,
                                                                        speed)])
        last = summary["false_positives"]["by_distance"][-1]
        self.assertEqual((last["from_cells"], last["to_cells"], last["count"]), (50.0, None, 1))
        self.assertIsNone(summary["false_negatives"]["median_speed_mps"])


class AttributionTest(unittest.TestCase):
    def test_polygon_distance_is_zero_inside_and_euclidean_outside(self):
        square = [[10, 10], [10, 14], [14, 14], [14, 10]]
        self.assertEqual(error_analysis.polygon_distance((12, 12), square), 0.0)
        self.assertAlmostEqual(error_analysis.polygon_distance((12, 20), square), 6.0)
        self.assertAlmostEqual(error_analysis.polygon_distance((17, 18), square), 5.0)
        self.assertEqual(error_analysis.polygon_distance((0, 0), []), np.inf)

    def test_blobs_go_to_the_nearest_object_within_reach(self):
        fp = np.zeros((40, 60), bool)
        fp[5:7, 5:7] = True      # 4 cells on a standing pedestrian
        fp[30, 30:33] = True     # 3 cells 2 cells beside a moving car
        fp[20, 55] = True        # 1 cell far from both
        objects = [
            {"id": 1, "class": "pedestrian", "moving": False, "speed_mps": 0.0,
             "footprint_cells": [[4, 4], [4, 8], [8, 8], [8, 4]]},
            {"id": 2, "class": "car", "moving": True, "speed_mps": 9.0,
             "footprint_cells": [[32, 25], [32, 40], [36, 40], [36, 25]]},
        ]
        cells = error_analysis.attribute_false_positives(fp, objects, near_cells=5.0)
        self.assertEqual(cells, {"standing pedestrian": 4, "moving car": 3, "no object": 1})
        self.assertEqual(error_analysis.attribute_false_positives(fp, [], 5.0), {"no object": 8})
        self.assertEqual(error_analysis.attribute_false_positives(np.zeros_like(fp), objects,
                                                                  5.0), {})

    def test_summary_shares_of_the_attribution(self):
        labels, occupied, speed = frame_with_object()
        pred = labels == ch.DYNAMIC
        pred[30:32, 40:42] = True  # 4 false positives on a standing cyclist
        objects = [{"id": 7, "class": "cyclist", "moving": False, "speed_mps": 0.1,
                    "footprint_cells": [[29, 39], [29, 43], [33, 43], [33, 39]]}]
        errors = error_analysis.frame_errors(pred, labels, occupied, speed, objects, 20.0)
        near = error_analysis.summarize([errors])["false_positives"]["by_nearest_object"]
        self.assertEqual(near, {"standing cyclist": {"cells": 4, "share": 1.0}})
        without = error_analysis.summarize([error_analysis.frame_errors(pred, labels, occupied,
                                                                        speed)])
        self.assertNotIn("by_nearest_object", without["false_positives"])


class ErrorAnalysisCommandTest(unittest.TestCase):
    def test_writes_the_report_and_the_picture(self):
        with tempfile.TemporaryDirectory() as root:
            shards.write_dataset(root, frames=3)
            out = os.path.join(root, "errors")
            # A stand-in CNN that calls every cell dynamic: its false positives are exactly the
            # occupied static cells and it misses nothing.
            test = error_analysis.data.open_split(root, "test")
            report, worst = error_analysis.analyse(
                test, lambda planes: np.ones(planes.shape[1:], bool))
            occupied_static = sum(int(((np.asarray(s.occupied[i]) > 0) &
                                       (np.asarray(s.labels[i]) != ch.DYNAMIC)).sum())
                                  for s in test for i in range(len(s)))
            cnn = report["overall"]["cnn"]
            self.assertGreater(occupied_static, 0)
            self.assertEqual(cnn["false_positives"]["count"], occupied_static)
            self.assertEqual(cnn["false_negatives"]["count"], 0)
            self.assertEqual(worst["recording"], "test-demo")
            self.assertEqual(int(worst["pred"].sum() - worst["truth"].sum()),
                             worst["false_positives"])
            picture = os.path.join(root, "errors.png")
            error_analysis.plots.error_map_figure(worst["occupied"], worst["truth"],
                                                  worst["pred"], picture, "test")
            with open(picture, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertIn("baseline", report["overall"])
            self.assertEqual(set(report["per_scenario"]), {"demo"})

            error_analysis.main(["--data", root, "--out", out])  # baseline alone
            with open(os.path.join(out, "errors.json"), encoding="utf-8") as f:
                saved = json.load(f)
            self.assertEqual(set(saved["overall"]), {"baseline"})
            self.assertEqual(saved["frame_step"], 1)

    def test_a_checkpoint_without_a_threshold_is_refused(self):
        with tempfile.TemporaryDirectory() as root:
            shards.write_dataset(root, frames=1)
            with self.assertRaises(SystemExit):
                error_analysis.main(["--data", root, "--out", root, "--checkpoint", "x.pt"])


if __name__ == "__main__":
    unittest.main()
