"""Recalibration of an exported model: the new version has the old graph and weights, the
threshold that validation chooses, the test metrics of that threshold, and a card; an existing
version is never overwritten."""
import os
import tempfile
import unittest

import onnx

from tiny_run import exported_tiny_model
from dogtrain import data, evaluate, export, metrics, recalibrate


def metadata(path):
    return {p.key: p.value for p in onnx.load(path).metadata_props}


class RecalibrateTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.data, _, cls.src = exported_tiny_model(cls.tmp.name, "run", "--threshold", "0.5",
                                                   "--training-data", "demo data")
        cls.out = os.path.join(cls.tmp.name, "models", "alex_fcn32s", "2")
        cls.work = os.path.join(cls.tmp.name, "work")
        cls.report = recalibrate.main(["--model", cls.src, "--data", cls.data, "--out", cls.out,
                                       "--work", cls.work, "--device", "cpu"])

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_the_graph_and_weights_are_the_source_models(self):
        old = onnx.load(os.path.join(self.src, "model.onnx"))
        new = onnx.load(os.path.join(self.out, "model.onnx"))
        self.assertEqual(new.graph.SerializeToString(), old.graph.SerializeToString())

    def test_the_threshold_is_the_one_validation_chooses(self):
        state_cfg = recalibrate.config_from_metadata(metadata(os.path.join(self.src,
                                                                           "model.onnx")))
        net, cfg = evaluate.load_net(os.path.join(self.work, "checkpoint.pt"), "cpu")
        self.assertEqual(cfg["arch"], state_cfg["arch"])
        val = evaluate.merge(evaluate.collect(
            data.open_split(self.data, "validation"),
            lambda planes: evaluate.predict(net, cfg, planes, "cpu")))
        want, _ = metrics.best_threshold(val["cnn"], val["truth"])
        props = metadata(os.path.join(self.out, "model.onnx"))
        self.assertEqual(float(props["dog.decision_threshold"]), want)
        self.assertEqual(self.report["cnn_threshold"], want)
        self.assertEqual(self.report["split"], "test")

    def test_the_metadata_carries_the_new_test_metrics_and_keeps_the_rest(self):
        old = metadata(os.path.join(self.src, "model.onnx"))
        new = metadata(os.path.join(self.out, "model.onnx"))
        self.assertEqual(new["dog.metrics"], export.metrics_summary(self.report))
        self.assertIn(f"test_f1_dynamic={self.report['overall']['cnn']['f1']:.6g}",
                      new["dog.metrics"])
        self.assertEqual(new["dog.training_data"], "demo data; decision threshold chosen on "
                         "validation recordings, 1 per family (dogtrain.recalibrate)")
        rewritten = {"dog.decision_threshold", "dog.metrics", "dog.training_data"}
        self.assertEqual({k: v for k, v in new.items() if k not in rewritten},
                         {k: v for k, v in old.items() if k not in rewritten})

    def test_the_net_is_rebuilt_from_the_metadata(self):
        cfg = recalibrate.config_from_metadata(metadata(os.path.join(self.src, "model.onnx")))
        self.assertEqual((cfg["arch"], cfg["width"], cfg["fc_size"], cfg["fc6_kernel"],
                          cfg["heads"], cfg["encoding"], cfg["range_t"], cfg["no_discretize"]),
                         ("alex_fcn32s", 8, 16, 3, True, 2, 20.0, False))
        with self.assertRaisesRegex(ValueError, "dog.fc"):
            recalibrate.config_from_metadata({"dog.architecture": "alex_fcn32s"})
        self.assertEqual(metadata(os.path.join(self.src, "model.onnx"))["dog.conv1"], "11x11/4")
        fine = dict(metadata(os.path.join(self.src, "model.onnx")), **{"dog.conv1": "11x11/2"})
        self.assertEqual(recalibrate.config_from_metadata(fine)["alex_conv1_stride"], 2)

    def test_the_card_names_the_source_and_both_thresholds(self):
        with open(os.path.join(self.out, "model.md"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("`models/alex_fcn32s/1`", text)
        self.assertIn(f"{self.report['cnn_threshold']:.2f} (was 0.50)", text)
        self.assertIn("Validation recordings per family: demo 1.", text)
        self.assertTrue(os.path.exists(os.path.join(self.out, "roc.png")))

    def test_a_missing_model_or_validation_split_is_named(self):
        missing = os.path.join(self.tmp.name, "models", "alex_fcn32s", "9")
        with self.assertRaisesRegex(SystemExit, "--model .*9: no model.onnx there"):
            recalibrate.main(["--model", missing, "--data", self.data, "--out", missing + "0",
                              "--work", self.work, "--device", "cpu"])
        with self.assertRaisesRegex(SystemExit, "no recordings in split 'val'"):
            recalibrate.main(["--model", self.src, "--data", self.data, "--out", missing,
                              "--work", self.work, "--val-split", "val", "--device", "cpu"])

    def test_a_given_threshold_is_used_and_the_source_recipe_carried(self):
        src = os.path.join(self.tmp.name, "models", "alex_fcn32s", "1")
        with open(os.path.join(src, "model.md"), "w", encoding="utf-8") as f:
            f.write("# alex_fcn32s — model card\n\n## Recipe\n\n| parameter | value |\n"
                    "|---|---|\n| optimiser | adam |\n\n## Test split\n\nold numbers\n")
        out = os.path.join(self.tmp.name, "models", "alex_fcn32s", "3")
        try:
            report = recalibrate.main(["--model", src, "--data", self.data, "--out", out,
                                       "--work", os.path.join(self.tmp.name, "work3"),
                                       "--threshold", "0.37", "--val-split", "none",
                                       "--device", "cpu"])
        finally:
            os.remove(os.path.join(src, "model.md"))
        self.assertEqual(report["cnn_threshold"], 0.37)
        props = metadata(os.path.join(out, "model.onnx"))
        self.assertEqual(float(props["dog.decision_threshold"]), 0.37)
        self.assertEqual(props["dog.training_data"], "demo data; decision threshold set to 0.37 "
                         "(dogtrain.recalibrate --threshold)")
        with open(os.path.join(out, "model.md"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("0.37 (was 0.50): given with `--threshold`.", text)
        self.assertIn("## Recipe (of `models/alex_fcn32s/1`)\n\n| parameter | value |", text)
        self.assertIn("| optimiser | adam |", text)
        self.assertNotIn("old numbers", text)
        with self.assertRaisesRegex(SystemExit, r"--threshold 1.5: expected a number in \(0, 1\]"):
            recalibrate.main(["--model", src, "--data", self.data, "--out", out + "x",
                              "--work", self.work, "--threshold", "1.5", "--device", "cpu"])

    def test_an_existing_version_is_not_overwritten(self):
        with self.assertRaisesRegex(SystemExit, "holds a model.onnx already"):
            recalibrate.main(["--model", self.src, "--data", self.data, "--out", self.src,
                              "--work", self.work, "--device", "cpu"])


if __name__ == "__main__":
    unittest.main()
