import math
import unittest

import torch

from dogtrain import losses


class LossTest(unittest.TestCase):
    def test_dynamic_weight_scales_dynamic_errors(self):
        # One wrong dynamic cell and one wrong static cell with the same logit margin.
        logits = torch.tensor([[[[2.0, -2.0]], [[-2.0, 2.0]]]])  # [1, 2, 1, 2]
        target = torch.tensor([[[1, 0]]])
        per_cell = math.log(1 + math.exp(4.0))
        w = 40.0
        loss = losses.weighted_segmentation_loss(logits, target, dynamic_weight=w)
        self.assertAlmostEqual(float(loss), (w * per_cell + per_cell) / (w + 1), places=5)

    def test_all_cells_ignored_gives_zero_not_nan(self):
        logits = torch.zeros(1, 2, 2, 2, requires_grad=True)
        target = torch.full((1, 2, 2), 255)
        loss = losses.weighted_segmentation_loss(logits, target)
        self.assertEqual(float(loss), 0.0)
        loss.backward()

    def test_equals_the_weighted_mean_over_valid_cells(self):
        gen = torch.Generator().manual_seed(4)
        logits = torch.randn(2, 2, 5, 7, generator=gen)
        target = torch.randint(0, 2, (2, 5, 7), generator=gen)
        target[0, :2] = 255
        want = torch.nn.functional.cross_entropy(logits, target, weight=torch.tensor([1.0, 40.0]),
                                                 ignore_index=255)
        got = losses.weighted_segmentation_loss(logits, target, dynamic_weight=40.0)
        self.assertAlmostEqual(float(got), float(want), places=5)

    def test_orientation_loss_only_on_dynamic_cells(self):
        heading = torch.tensor([[0.0, 1.0]])
        sin_pred = torch.tensor([[0.0, 5.0]], requires_grad=True)
        cos_pred = torch.tensor([[1.0, 5.0]], requires_grad=True)
        mask = torch.tensor([[True, False]])
        loss = losses.orientation_loss(sin_pred, cos_pred, heading, mask)
        self.assertAlmostEqual(float(loss), 0.0, places=6)
        loss.backward()
        self.assertEqual(float(sin_pred.grad[0, 1]), 0.0)
        none = losses.orientation_loss(sin_pred, cos_pred, heading, torch.zeros_like(mask))
        self.assertEqual(float(none), 0.0)

    def test_distillation_known_answer_and_ignored_cells(self):
        # Cell 0: teacher (0.5, 0.5) against student (0.8, 0.2) at temperature 1; cell 1 ignored.
        student = torch.tensor([[[[math.log(0.8), 0.0]], [[math.log(0.2), 9.0]]]],
                               requires_grad=True)  # [1, 2, 1, 2]
        teacher = torch.tensor([[[[0.0, -9.0]], [[0.0, 9.0]]]])
        valid = torch.tensor([[[True, False]]])
        loss = losses.distillation_loss(student, teacher, valid, temperature=1.0)
        want = 0.5 * math.log(0.5 / 0.8) + 0.5 * math.log(0.5 / 0.2)
        self.assertAlmostEqual(float(loss), want, places=5)
        loss.backward()
        self.assertEqual(float(student.grad[0, 0, 0, 1]), 0.0)  # the ignored cell
        # The gradient moves the student's dynamic logit up, towards the teacher's 0.5.
        self.assertLess(float(student.grad[0, 1, 0, 0]), 0.0)

    def test_distillation_is_zero_at_the_teacher_and_scaled_by_temperature_squared(self):
        gen = torch.Generator().manual_seed(7)
        teacher = torch.randn(2, 2, 4, 5, generator=gen)
        valid = torch.ones(2, 4, 5, dtype=torch.bool)
        self.assertAlmostEqual(float(losses.distillation_loss(teacher, teacher, valid)), 0.0,
                               places=6)
        student = torch.randn(2, 2, 4, 5, generator=gen)
        t = 3.0
        soft = losses.distillation_loss(student / t, teacher / t, valid, temperature=1.0)
        self.assertAlmostEqual(float(losses.distillation_loss(student, teacher, valid, t)),
                               float(soft) * t * t, places=5)
        none = losses.distillation_loss(student, teacher, torch.zeros_like(valid))
        self.assertEqual(float(none), 0.0)


if __name__ == "__main__":
    unittest.main()
