"""Warm start from an exported model.onnx: the continued net computes what the export computed,
its batch norms stay frozen while it trains, a finer net of the family starts incrementally
from it, and a model of another configuration is refused."""
import os
import tempfile
import unittest

import torch

from tiny_run import exported_tiny_model, train_args
from dogtrain import card, nets, train, warm_start


class WarmStartTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.data, cls.first_run, cls.model_dir = exported_tiny_model(cls.tmp.name, "first")
        cls.onnx = os.path.join(cls.model_dir, "model.onnx")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def trained_first_net(self):
        state = torch.load(os.path.join(self.first_run, "checkpoint.pt"))
        net = nets.from_config(state["config"])
        net.load_state_dict(state["model"])
        return net.eval(), state["config"]

    def test_the_warm_net_computes_the_exported_function(self):
        first, cfg = self.trained_first_net()
        warm = nets.from_config(cfg)
        copied = warm_start.load_onnx_weights(warm, self.onnx, cfg).copied
        self.assertGreater(copied, 10)
        x = torch.rand(2, 3, 64, 64)
        with torch.no_grad():
            want = first(x)
            warm.train()  # as train.py runs it: dropout off below, batch norms frozen
            warm_start.freeze_batch_norm(warm)
            for m in warm.modules():
                if isinstance(m, torch.nn.Dropout2d):
                    m.eval()
            got = warm(x)
        for key in ("score", "sin", "cos"):
            torch.testing.assert_close(got[key], want[key], rtol=1e-4, atol=1e-4)

    def test_training_from_the_export_keeps_the_batch_norms_frozen(self):
        run = os.path.join(self.tmp.name, "continued")
        _, history = train.train(train_args(self.data, run, "--iters", "4", "--init-onnx",
                                            self.onnx))
        self.assertEqual([h["iter"] for h in history], [2, 4])
        state = torch.load(os.path.join(run, "checkpoint.pt"))
        self.assertEqual(state["config"]["init_onnx"], self.onnx)
        means = [v for k, v in state["model"].items() if k.endswith("running_mean")]
        variances = [v for k, v in state["model"].items() if k.endswith("running_var")]
        self.assertTrue(means)
        self.assertTrue(all(torch.count_nonzero(m) == 0 for m in means))
        self.assertTrue(all(torch.allclose(v, torch.full_like(v, 1 - 1e-5)) for v in variances))
        # The weights moved on from the export's.
        first, _ = self.trained_first_net()
        folded = nets.fold_batch_norm(first).state_dict()
        self.assertFalse(torch.equal(state["model"]["fc.0.weight"], folded["fc.0.weight"]))

    def test_a_model_of_another_configuration_is_refused(self):
        _, cfg = self.trained_first_net()
        wider = dict(cfg, width=16)
        with self.assertRaisesRegex(ValueError, r"dog\.width is '8'; this run needs '16'"):
            warm_start.load_onnx_weights(nets.from_config(wider), self.onnx, wider)
        other = dict(cfg, arch="vgg_fcn32s")
        with self.assertRaisesRegex(ValueError, r"dog\.architecture is 'alex_fcn32s'"):
            warm_start.load_onnx_weights(nets.from_config(other), self.onnx, other)

    def test_a_finer_net_starts_incrementally_from_a_coarser_export(self):
        first, cfg = self.trained_first_net()
        finer_cfg = dict(cfg, arch="alex_fcn4s")
        finer = nets.from_config(finer_cfg)
        fresh = nets.from_config(finer_cfg).state_dict()
        copied = warm_start.load_onnx_weights(finer, self.onnx, finer_cfg).copied
        exported = nets.fold_batch_norm(first).state_dict()
        state = finer.state_dict()
        self.assertGreater(copied, 10)
        # Backbone, fc and score layers come from the export ...
        for name in ("stages.0.0.weight", "fc.0.weight", "seg.score_fr.weight",
                     "sin_head.score_fr.bias"):
            torch.testing.assert_close(state[name], exported[name])
        # ... the layers Alex-4s adds or resizes start as from scratch: zero skip scores,
        # bilinear upsamplings.
        for name in ("seg.skip_scores.0.weight", "seg.skip_scores.1.bias", "seg.ups.0.weight",
                     "seg.ups.1.weight", "seg.final.weight", "cos_head.final.weight"):
            torch.testing.assert_close(state[name], fresh[name])
        self.assertEqual(tuple(state["seg.final.weight"].shape)[2:], (8, 8))  # x4, not x32
        self.assertTrue(warm_start.is_incremental("vgg_fcn32s", "vgg_fcn8s"))
        self.assertFalse(warm_start.is_incremental("alex_fcn16s", "alex_fcn16s"))

    def test_a_stride_2_alexnet_starts_from_a_stride_4_export(self):
        first, cfg = self.trained_first_net()
        same = warm_start.load_onnx_weights(nets.from_config(cfg), self.onnx, cfg)
        self.assertIsNone(same.conv1_change)
        fine_cfg = dict(cfg, alex_conv1_stride=2)
        fine = nets.from_config(fine_cfg)
        loaded = warm_start.load_onnx_weights(fine, self.onnx, fine_cfg)
        self.assertGreater(loaded.copied, 10)
        self.assertEqual(loaded.conv1_change, ("11x11/4", "11x11/2"))
        exported = nets.fold_batch_norm(first).state_dict()
        torch.testing.assert_close(fine.state_dict()["stages.0.0.weight"],
                                   exported["stages.0.0.weight"])
        self.assertEqual(fine.stages[0][0].stride, (2, 2))
        # The run records it, and its export says so (dog.conv1), so that the net is rebuilt
        # as it was trained.
        run = os.path.join(self.tmp.name, "fine")
        train.train(train_args(self.data, run, "--iters", "2", "--init-onnx", self.onnx,
                               "--alex-conv1-stride", "2"))
        state = torch.load(os.path.join(run, "checkpoint.pt"))
        self.assertEqual(state["config"]["alex_conv1_stride"], 2)
        self.assertEqual(nets.from_config(state["config"]).stages[0][0].stride, (2, 2))
        self.assertIn("first convolution 11×11/2, then a 3×3/2 max pool",
                      card.recipe_architecture(state["config"]))

    def test_a_finer_export_or_another_family_is_refused(self):
        with self.assertRaisesRegex(ValueError, "'alex_fcn4s'; this run needs 'alex_fcn32s' or "
                                                "a coarser net of its family"):
            warm_start.is_incremental("alex_fcn4s", "alex_fcn32s")
        with self.assertRaisesRegex(ValueError, "'vgg_fcn32s'; this run needs 'alex_fcn4s'"):
            warm_start.is_incremental("vgg_fcn32s", "alex_fcn4s")

    def test_the_card_names_an_incremental_start(self):
        _, cfg = self.trained_first_net()
        same = card.warm_start_row(dict(cfg, init_onnx=self.onnx))
        self.assertIn("the weights of `alex_fcn32s/1/model.onnx`", same)
        self.assertNotIn("incremental", same)
        finer = card.warm_start_row(dict(cfg, arch="alex_fcn4s", init_onnx=self.onnx))
        self.assertIn("incremental from `alex_fcn32s`: the skip scores and upsamplings of "
                      "`alex_fcn4s` start as from scratch", finer)

    def test_a_net_without_batch_norm_is_refused(self):
        _, cfg = self.trained_first_net()
        plain = dict(cfg, batch_norm=False)
        with self.assertRaisesRegex(ValueError, "--no-batch-norm"):
            warm_start.load_onnx_weights(nets.from_config(plain), self.onnx, plain)


if __name__ == "__main__":
    unittest.main()
