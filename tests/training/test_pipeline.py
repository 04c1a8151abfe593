"""Tiny end-to-end run of the training pipeline on the CPU: train -> evaluate -> export -> card."""
import os
import tempfile
import unittest

import onnx

import shards
from dogtrain import card, error_analysis, evaluate, export, train


class PipelineTest(unittest.TestCase):
    def test_train_evaluate_export_card(self):
        with tempfile.TemporaryDirectory() as tmp:
            data = os.path.join(tmp, "data")
            shards.write_dataset(data)
            run = os.path.join(tmp, "run")
            _, history = train.train(train.parse_args([
                "--data", data, "--out", run, "--arch", "alex_fcn32s", "--width", "8",
                "--fc-size", "16", "--heads", "--iters", "6", "--batch", "2", "--crop", "32",
                "--rotate", "--workers", "0", "--log-every", "3", "--device", "cpu"]))
            self.assertEqual([h["iter"] for h in history], [3, 6])
            self.assertTrue(os.path.exists(os.path.join(run, "learning_curve.png")))
            report = evaluate.main(["--data", data, "--checkpoint",
                                    os.path.join(run, "checkpoint.pt"), "--out",
                                    os.path.join(run, "eval"), "--device", "cpu"])
            self.assertIn("cnn", report["overall"])
            self.assertGreater(report["overall"]["occupied_cells"], 0)
            self.assertTrue(0.0 <= report["cnn_threshold"] <= 1.0)
            # The error analysis counts the same confusion as evaluate, at the report's threshold.
            errors = error_analysis.main([
                "--data", data, "--checkpoint", os.path.join(run, "checkpoint.pt"), "--report",
                os.path.join(run, "eval", "report.json"), "--out", os.path.join(run, "errors"),
                "--device", "cpu"])
            self.assertEqual(errors["cnn_threshold"], report["cnn_threshold"])
            for method, key in (("cnn", "cnn"), ("baseline", "baseline")):
                ours, theirs = errors["overall"][method], report["overall"][key]
                self.assertEqual((ours["true_positives"], ours["false_positives"]["count"],
                                  ours["false_negatives"]["count"]),
                                 (theirs["tp"], theirs["fp"], theirs["fn"]), method)
            self.assertTrue(os.path.exists(os.path.join(run, "errors", "errors.png")))
            model_dir = os.path.join(tmp, "models", "alex_fcn32s", "1")
            export.main(["--checkpoint", os.path.join(run, "checkpoint.pt"), "--out", model_dir,
                         "--rows", "60", "--cols", "90", "--metrics",
                         os.path.join(run, "eval", "report.json")])
            proto = onnx.load(os.path.join(model_dir, "model.onnx"))
            props = {p.key: p.value for p in proto.metadata_props}
            self.assertEqual(props["dog.architecture"], "alex_fcn32s")
            self.assertEqual(props["dog.rows"], "60")
            self.assertEqual(props["dog.orientation_heads"], "linear")
            self.assertAlmostEqual(float(props["dog.decision_threshold"]),
                                   report["cnn_threshold"])
            metrics = dict(kv.split("=") for kv in props["dog.metrics"].split(";"))
            self.assertIn("test_f1_dynamic", metrics)
            float(metrics["test_accuracy"])
            self.assertEqual([o.name for o in proto.graph.output], ["scores", "sin", "cos"])
            card.main(["--run", run, "--model", model_dir])
            with open(os.path.join(model_dir, "model.md"), encoding="utf-8") as f:
                text = f.read()
            self.assertIn("Nuss baseline", text)
            self.assertTrue(os.path.exists(os.path.join(model_dir, "roc.png")))
            # The error analysis of the run goes into the card, with its picture.
            self.assertIn("## Where the false positives are", text)
            self.assertIn(f"| all | {errors['overall']['cnn']['false_positives']['count']} |", text)
            self.assertTrue(os.path.exists(os.path.join(model_dir, "errors.png")))


if __name__ == "__main__":
    unittest.main()
