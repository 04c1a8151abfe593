"""The networks: output shapes at every architecture, and batch-norm folding for export."""
import unittest

import torch
from torch import nn

from dogtrain import conv1, nets


class NetsTest(unittest.TestCase):
    def test_every_architecture_keeps_the_input_size(self):
        variants = [(arch, 4) for arch in nets.ARCHS] + [(a, 2) for a in nets.ALEX_ARCHS]
        for arch, conv1_stride in variants:
            net = nets.build(arch, width=4, fc_size=8, orientation_heads=True,
                             alex_conv1_stride=conv1_stride).eval()
            with torch.no_grad():
                out = net(torch.rand(2, 3, 64, 96))
            self.assertEqual(tuple(out["score"].shape), (2, 2, 64, 96), (arch, conv1_stride))
            self.assertEqual(tuple(out["sin"].shape), (2, 1, 64, 96), (arch, conv1_stride))

    def test_a_stride_2_alexnet_sees_at_least_what_the_stride_4_one_sees(self):
        # The same weights: the first stage of the stride-2 net is the stride-4 one's response
        # maximised over the neighbouring stride-2 positions, so never below it, and above it
        # where a small object falls between two stride-4 samples.
        torch.manual_seed(5)
        coarse = nets.build("alex_fcn4s", width=4, fc_size=8).eval()
        fine = nets.build("alex_fcn4s", width=4, fc_size=8, alex_conv1_stride=2).eval()
        fine.load_state_dict(coarse.state_dict())  # the same parameters, name for name
        x = torch.zeros(1, 3, 64, 64)
        x[:, :, 30:33, 30:33] = 1.0  # a 3 x 3 object centred on cell 31: between samples 28, 32
        with torch.no_grad():
            a, b = coarse.stages[0](x), fine.stages[0](x)
        self.assertEqual(a.shape, b.shape)  # both at stride 4
        self.assertTrue(torch.all(b >= a - 1e-6))
        self.assertTrue(torch.any(b > a + 1e-3))
        self.assertEqual(fine.stages[0][0].stride, (2, 2))
        self.assertEqual(conv1.of_config({"arch": "alex_fcn4s", "alex_conv1_stride": 2}),
                         "11x11/2")
        self.assertEqual(conv1.of_config({"arch": "vgg_fcn8s"}), "3x3/1")

    def test_the_conv1_stride_is_refused_where_it_does_not_apply(self):
        with self.assertRaisesRegex(ValueError, "expected 4 or 2 \\(AlexNet only\\), got 2 for "
                                                "vgg_fcn32s"):
            nets.build("vgg_fcn32s", alex_conv1_stride=2)
        with self.assertRaisesRegex(ValueError, "got 3 for alex_fcn32s"):
            nets.build("alex_fcn32s", alex_conv1_stride=3)

    def test_folded_batch_norm_computes_the_same_function_without_batch_norm(self):
        torch.manual_seed(3)
        for arch in ("vgg_fcn8s", "alex_fcn4s"):
            net = nets.build(arch, width=4, fc_size=8, orientation_heads=True, batch_norm=True)
            net.train()
            with torch.no_grad():  # non-trivial running statistics and affine parameters
                for _ in range(3):
                    net(torch.rand(2, 3, 64, 64) * 3.0)
                for m in net.modules():
                    if isinstance(m, nn.BatchNorm2d):
                        m.weight.uniform_(0.5, 2.0)
                        m.bias.uniform_(-0.5, 0.5)
            net.eval()
            folded = nets.fold_batch_norm(net)
            self.assertFalse(any(isinstance(m, nn.BatchNorm2d) for m in folded.modules()), arch)
            self.assertTrue(any(isinstance(m, nn.BatchNorm2d) for m in net.modules()),
                            "folding must not modify the trained network")
            x = torch.rand(1, 3, 64, 64)
            with torch.no_grad():
                want, got = net(x), folded(x)
            for key in want:
                torch.testing.assert_close(got[key], want[key], rtol=1e-4, atol=1e-5,
                                           msg=f"{arch} {key}")


if __name__ == "__main__":
    unittest.main()
