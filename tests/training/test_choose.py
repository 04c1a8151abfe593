"""dogtrain.choose: each model's threshold is the one validation chooses, the confirming split is
scored at that threshold, and a candidate replaces the incumbent only when it gains the margin
on both splits; malformed flags are refused naming the flag."""
import contextlib
import io
import json
import os
import tempfile
import unittest

import shards
from tiny_run import exported_tiny_model, train_args
from dogtrain import choose, data, evaluate, export, metrics, recalibrate, train


def result(select_f1, confirm_f1):
    """A measure() result with only the numbers decide() reads."""
    return {"select": {"overall": {"f1": select_f1}}, "confirm": {"overall": {"f1": confirm_f1}}}


class DecideTest(unittest.TestCase):
    def test_the_best_on_the_selection_split_replaces_when_both_gains_reach_the_margin(self):
        results = {"incumbent": result(0.864, 0.834), "G": result(0.870, 0.845),
                   "I": result(0.884, 0.840)}
        verdict = choose.decide(results, "incumbent", 0.005)
        self.assertEqual(verdict["best"], "I")
        self.assertTrue(verdict["replace"])
        self.assertAlmostEqual(verdict["gain_select"], 0.020)
        self.assertAlmostEqual(verdict["gain_confirm"], 0.006)
        self.assertIn("I replaces incumbent", verdict["reason"])

    def test_a_loss_on_the_confirming_split_keeps_the_incumbent(self):
        # The runs of decisions D23: the best on validation is below version 5 on the second split.
        results = {"incumbent": result(0.8638, 0.8344), "G": result(0.8706, 0.8260),
                   "H": result(0.8823, 0.8371), "I": result(0.8837, 0.8296)}
        verdict = choose.decide(results, "incumbent", 0.005)
        self.assertEqual(verdict["best"], "I")
        self.assertFalse(verdict["replace"])
        self.assertIn("-0.0048 on the confirming split", verdict["reason"])
        self.assertNotIn("selection split", verdict["reason"])

    def test_a_gain_of_exactly_the_margin_counts_and_one_below_does_not(self):
        exact = choose.decide({"incumbent": result(0.864, 0.834), "X": result(0.869, 0.839)},
                              "incumbent", 0.005)
        self.assertTrue(exact["replace"])
        short = choose.decide({"incumbent": result(0.864, 0.834), "X": result(0.8689, 0.850)},
                              "incumbent", 0.005)
        self.assertFalse(short["replace"])
        self.assertIn("+0.0049 on the selection split", short["reason"])


class ChooseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.data, _, model_dir = exported_tiny_model(cls.tmp.name, "run")
        cls.incumbent = os.path.join(model_dir, "model.onnx")
        # A second net, trained longer, as the candidate that differs.
        run = os.path.join(cls.tmp.name, "longer")
        train.train(train_args(cls.data, run, "--iters", "12"))
        longer_dir = os.path.join(cls.tmp.name, "models", "alex_fcn32s", "2")
        export.main(["--checkpoint", os.path.join(run, "checkpoint.pt"), "--out", longer_dir,
                     "--rows", "64", "--cols", "64"])
        cls.longer = os.path.join(longer_dir, "model.onnx")
        # The confirming split: other recordings (another seed) of the same shape.
        cls.confirm = os.path.join(cls.tmp.name, "confirm")
        shards.write_dataset(cls.confirm, rows=64, cols=64, frames=4, seed=7)
        cls.out = os.path.join(cls.tmp.name, "choice")
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            cls.results, cls.verdict = choose.main([
                "--incumbent", cls.incumbent, "--candidate", f"same={cls.incumbent}",
                "--candidate", f"longer={cls.longer}", "--data", cls.data,
                "--confirm", cls.confirm, "--out", cls.out, "--device", "cpu"])
        cls.printed = printed.getvalue()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_each_threshold_is_validations_f1_best_and_confirm_is_scored_at_it(self):
        for name, path in (("incumbent", self.incumbent), ("longer", self.longer)):
            net, cfg = recalibrate.load_export(path)
            predictor = lambda planes: evaluate.predict(net, cfg, planes, "cpu")  # noqa: E731
            val = evaluate.merge(evaluate.collect(data.open_split(self.data, "validation"),
                                                  predictor))
            threshold, f1 = metrics.best_threshold(val["cnn"], val["truth"])
            got = self.results[name]
            self.assertEqual(got["threshold"], threshold)
            self.assertAlmostEqual(got["select"]["overall"]["f1"], f1)
            confirm = evaluate.merge(evaluate.collect(data.open_split(self.confirm, "validation"),
                                                      predictor))
            want = metrics.classification_metrics(confirm["cnn"] >= threshold, confirm["truth"])
            self.assertAlmostEqual(got["confirm"]["overall"]["f1"], want["f1"])
            self.assertEqual(got["confirm"]["overall"]["tp"], want["tp"])

    def test_the_incumbent_listed_again_gains_nothing_and_does_not_replace_it(self):
        same = self.results["same"]
        self.assertEqual(same["threshold"], self.results["incumbent"]["threshold"])
        self.assertEqual(same["confirm"]["overall"],
                         self.results["incumbent"]["confirm"]["overall"])
        self.assertEqual(self.verdict, choose.decide(self.results, "incumbent", 0.005))
        alone = choose.decide({k: self.results[k] for k in ("incumbent", "same")}, "incumbent",
                              0.005)
        self.assertEqual((alone["gain_select"], alone["gain_confirm"], alone["replace"]),
                         (0.0, 0.0, False))

    def test_the_table_and_the_json_carry_every_model_and_the_verdict(self):
        for name in ("incumbent", "same", "longer"):
            self.assertIn(f"| {name} | ", self.printed)
        self.assertIn(self.verdict["reason"], self.printed)
        with open(os.path.join(self.out, "choose.json"), encoding="utf-8") as f:
            saved = json.load(f)
        self.assertEqual(saved["verdict"], self.verdict)
        self.assertEqual(set(saved["models"]), {"incumbent", "same", "longer"})
        self.assertEqual(saved["margin"], 0.005)


class FlagsTest(unittest.TestCase):
    def refused(self, argv, flag):
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr), self.assertRaises(SystemExit):
            choose.parse_args(argv)
        self.assertIn(flag, stderr.getvalue())
        return stderr.getvalue()

    def test_malformed_flags_are_refused_naming_the_flag(self):
        with tempfile.NamedTemporaryFile(suffix=".onnx") as model:
            base = ["--incumbent", model.name, "--data", "d", "--confirm", "c"]
            message = self.refused(base + ["--candidate", "no-equals-sign"], "--candidate")
            self.assertIn("NAME=PATH", message)
            self.refused(base + ["--candidate", "incumbent=" + model.name], "--candidate")
            self.refused(base + ["--candidate", f"a={model.name}", "--candidate",
                                 f"a={model.name}"], "--candidate")
            message = self.refused(base + ["--candidate", "a=/no/such/model.onnx"],
                                   "--candidate a")
            self.assertIn("/no/such/model.onnx", message)
            self.refused(base + ["--candidate", f"a={model.name}", "--margin", "-0.1"],
                         "--margin")
            self.refused(base + ["--candidate", f"a={model.name}", "--frame-step", "0"],
                         "--frame-step")


if __name__ == "__main__":
    unittest.main()
