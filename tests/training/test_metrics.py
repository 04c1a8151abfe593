import math
import unittest

import numpy as np

from dogtrain import metrics


class MetricsTest(unittest.TestCase):
    def test_perfect_and_random_auc(self):
        fpr, tpr, _ = metrics.roc_curve([0.9, 0.8, 0.2, 0.1], [1, 1, 0, 0])
        self.assertAlmostEqual(metrics.auc(fpr, tpr), 1.0)
        fpr, tpr, _ = metrics.roc_curve([0.1, 0.2, 0.8, 0.9], [1, 1, 0, 0])
        self.assertAlmostEqual(metrics.auc(fpr, tpr), 0.0)
        # All scores equal: a single diagonal step, AUC 0.5.
        fpr, tpr, _ = metrics.roc_curve([0.5] * 4, [1, 0, 1, 0])
        self.assertAlmostEqual(metrics.auc(fpr, tpr), 0.5)

    def test_known_auc(self):
        # Pairs (pos, neg): pos scores 0.9, 0.4; neg scores 0.6, 0.2 -> 3 of 4 pairs ordered.
        fpr, tpr, thr = metrics.roc_curve([0.9, 0.4, 0.6, 0.2], [1, 1, 0, 0])
        self.assertAlmostEqual(metrics.auc(fpr, tpr), 0.75)
        self.assertTrue(math.isinf(thr[0]))

    def test_classification_metrics(self):
        m = metrics.classification_metrics([1, 1, 0, 0, 1], [1, 0, 0, 1, 1])
        self.assertEqual((m["tp"], m["fp"], m["fn"], m["tn"]), (2, 1, 1, 1))
        self.assertAlmostEqual(m["accuracy"], 0.6)
        self.assertAlmostEqual(m["precision"], 2 / 3)
        self.assertAlmostEqual(m["recall"], 2 / 3)
        self.assertAlmostEqual(m["f1"], 2 / 3)

    def test_circular_mean_wraps_and_counts_each_angle_once(self):
        # 179 and -179 degrees point almost the same way: their mean is 180, not 0.
        self.assertAlmostEqual(abs(metrics.circular_mean(np.radians([179.0, -179.0]))), math.pi)
        self.assertAlmostEqual(metrics.circular_mean([0.0, math.pi / 2, math.pi / 2]),
                               math.atan2(2.0, 1.0))

    def test_angle_difference_wraps(self):
        d = metrics.angle_difference(math.radians(179), math.radians(-179))
        self.assertAlmostEqual(math.degrees(float(d)), 2.0, places=6)
        stats = metrics.heading_error_stats([0.0, math.pi / 2], [0.0, 0.0])
        self.assertAlmostEqual(stats["mean_deg"], 45.0)

    def test_best_threshold(self):
        scores = np.array([0.1, 0.35, 0.4, 0.8, 0.9])
        t, f1 = metrics.best_threshold(scores, [0, 0, 1, 1, 1])
        self.assertAlmostEqual(f1, 1.0)
        self.assertTrue(0.35 < t <= 0.4)

    def test_best_threshold_is_the_decimal_it_names(self):
        # Exported as dog.decision_threshold: 0.94, not linspace's 0.9400000000000001.
        t, _ = metrics.best_threshold(np.array([0.935, 0.945]), [0, 1])
        self.assertEqual(repr(t), "0.94")


if __name__ == "__main__":
    unittest.main()
