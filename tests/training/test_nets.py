"""The networks: output shapes at every architecture, and batch-norm folding for export."""
import unittest

import torch
from torch import nn

from dogtrain import nets


class NetsTest(unittest.TestCase):
    def test_every_architecture_keeps_the_input_size(self):
        for arch in nets.ARCHS:
            net = nets.build(arch, width=4, fc_size=8, orientation_heads=True).eval()
            with torch.no_grad():
                out = net(torch.rand(2, 3, 64, 96))
            self.assertEqual(tuple(out["score"].shape), (2, 2, 64, 96), arch)
            self.assertEqual(tuple(out["sin"].shape), (2, 1, 64, 96), arch)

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
