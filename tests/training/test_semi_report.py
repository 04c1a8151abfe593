"""The semi-supervised report: automatic labels scored against the truth, runs compared."""
import json
import os
import tempfile
import unittest

import numpy as np

from dogtrain import channels as ch
from dogtrain import semi_report


def write_shard(root, name, labels, occupied):
    folder = os.path.join(root, name)
    os.makedirs(folder, exist_ok=True)
    n, rows, cols = labels.shape
    np.save(os.path.join(folder, "planes.npy"), np.zeros((n, ch.NUM_CHANNELS, rows, cols), np.float16))
    np.save(os.path.join(folder, "labels.npy"), labels.astype(np.uint8))
    np.save(os.path.join(folder, "heading.npy"), np.zeros(labels.shape, np.float16))
    np.save(os.path.join(folder, "occupied.npy"), occupied.astype(np.uint8))
    with open(os.path.join(folder, "meta.json"), "w", encoding="utf-8") as f:
        json.dump({"name": name, "split": "train", "frames": n, "rows": rows, "cols": cols}, f)
    with open(os.path.join(root, "manifest.json"), "w", encoding="utf-8") as f:
        json.dump({"recordings": [{"name": name, "split": "train", "frames": n}]}, f)


def report(auc, f1):
    cnn = {"auc": auc, "f1": f1, "precision": 0.5, "recall": 0.5, "accuracy": 0.9}
    return {"overall": {"cnn": cnn}, "cnn_threshold": 0.5,
            "headings": {"faster_than_2mps": {"cnn": {"mean_deg": 30.0}}}}


class SemiReportTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.work = self.tmp.name
        occupied = np.zeros((1, 4, 4), bool)
        occupied[0, :2, :] = True  # 8 occupied cells
        truth = np.full((1, 4, 4), ch.STATIC, np.uint8)
        truth[0, 0, :] = ch.DYNAMIC  # 4 truly dynamic occupied cells
        auto = np.full((1, 4, 4), ch.STATIC, np.uint8)
        auto[0, 0, :3] = ch.DYNAMIC  # 3 of them found
        auto[0, 1, :2] = ch.DYNAMIC  # 2 false positives
        auto[0, 3, 3] = ch.DYNAMIC  # not occupied: not counted
        write_shard(os.path.join(self.work, "auto_shards"), "arterial-s501", auto, occupied)
        write_shard(os.path.join(self.work, "unlabelled_truth"), "arterial-s501", truth, occupied)

    def tearDown(self):
        self.tmp.cleanup()

    def test_automatic_labels_are_scored_on_occupied_cells(self):
        q = semi_report.auto_label_quality(os.path.join(self.work, "auto_shards"),
                                           os.path.join(self.work, "unlabelled_truth"))
        self.assertEqual((q["frames"], q["occupied_cells"], q["dynamic_cells"]), (1, 8, 5))
        self.assertAlmostEqual(q["against_truth"]["precision"], 3 / 5)
        self.assertAlmostEqual(q["against_truth"]["recall"], 3 / 4)
        self.assertEqual(q["against_truth"]["truth_dynamic_cells"], 4)

    def write_runs(self, without, with_):
        for path, r in (("start", report(0.70, 0.20)), ("without/eval", without),
                        ("with/eval", with_)):
            os.makedirs(os.path.join(self.work, "runs", path), exist_ok=True)
            with open(os.path.join(self.work, "runs", path, "report.json"), "w") as f:
                json.dump(r, f)

    def test_verdict_compares_with_and_without(self):
        for without, with_, verdict in ((report(0.80, 0.30), report(0.75, 0.25), "hurt"),
                                        (report(0.80, 0.30), report(0.82, 0.31), "helped"),
                                        (report(0.80, 0.30), report(0.802, 0.29),
                                         "made no clear difference")):
            self.write_runs(without, with_)
            semi_report.main(["--work", self.work, "--iters", "100", "--min-p", "0.5"])
            with open(os.path.join(self.work, "semi_supervised.json")) as f:
                result = json.load(f)
            self.assertEqual(result["verdict"], verdict)
            self.assertAlmostEqual(result["delta_auc"], with_["overall"]["cnn"]["auc"] - 0.80)
            with open(os.path.join(self.work, "semi_supervised.md")) as f:
                text = f.read()
            self.assertIn(f"automatic labels {verdict}", text)
            self.assertIn("precision 0.600, recall 0.750", text)
            self.assertIn("+ 100 iterations on labelled + automatic labels", text)


if __name__ == "__main__":
    unittest.main()
