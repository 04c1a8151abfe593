"""Distillation from an exported teacher: a student trained only on the teacher's scores moves
towards them, and a teacher that sees other inputs than the run is refused by name."""
import os
import tempfile
import unittest

import torch

from tiny_run import exported_tiny_model, train_args
from dogtrain import card, data, distill, nets, train


def disagreement(net, teacher, x):
    """Mean absolute difference of the dynamic probabilities of `net` and `teacher` on `x`."""
    with torch.no_grad():
        mine = torch.softmax(net(x)["score"], 1)[:, 1]
        theirs = torch.softmax(teacher(x)["score"], 1)[:, 1]
    return float((mine - theirs).abs().mean())


class DistillTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.data, _, model_dir = exported_tiny_model(cls.tmp.name, "teacher_run")
        cls.onnx = os.path.join(model_dir, "model.onnx")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_the_teacher_computes_its_export_and_is_frozen(self):
        args = train_args(self.data, os.path.join(self.tmp.name, "unused"))
        teacher = distill.load_teacher(self.onnx, vars(args), "cpu")
        self.assertEqual(teacher.architecture, "alex_fcn32s")
        self.assertFalse(teacher.net.training)
        self.assertFalse(any(p.requires_grad for p in teacher.net.parameters()))
        state = torch.load(os.path.join(self.tmp.name, "teacher_run", "checkpoint.pt"))
        trained = nets.from_config(state["config"])
        trained.load_state_dict(state["model"])
        x = torch.rand(1, 3, 64, 64)
        with torch.no_grad():
            self.assertTrue(torch.allclose(teacher.net(x)["score"], trained.eval()(x)["score"],
                                           atol=1e-4))

    def test_a_distilled_student_moves_towards_the_teacher(self):
        # Another seed and width than the teacher's run; distillation loss only (weight 1)
        # against a control trained on the labels only (weight 0), from the same start.
        def student(name, weight):
            return train_args(self.data, os.path.join(self.tmp.name, name), "--iters", "60",
                              "--seed", "5", "--width", "4", "--lr", "1e-3", "--lr-policy",
                              "fixed", "--crop", "64", "--teacher", self.onnx,
                              "--distill-weight", weight, "--distill-temperature", "1")
        distilled, control = student("distilled", "1"), student("control", "0")
        teacher = distill.load_teacher(self.onnx, vars(distilled), "cpu").net
        frames = data.DogDataset(data.open_splits([self.data], ["train"]))
        x = torch.stack([frames[i]["input"] for i in range(len(frames))])  # full 64 x 64 frames
        torch.manual_seed(distilled.seed)
        start = disagreement(train.make_net(distilled).eval(), teacher, x)
        net, history = train.train(distilled)
        self.assertEqual(history[-1]["iter"], 60)
        self.assertGreater(history[-1]["distill_loss"], 0.0)
        after = disagreement(net.eval(), teacher, x)
        alone = disagreement(train.train(control)[0].eval(), teacher, x)
        self.assertLess(after, 0.8 * start)
        self.assertLess(after, 0.8 * alone)
        state = torch.load(os.path.join(self.tmp.name, "distilled", "checkpoint.pt"))
        self.assertEqual(state["config"]["teacher"], self.onnx)

    def test_the_card_names_the_teacher_and_the_mix(self):
        cfg = vars(train_args(self.data, "run", "--teacher", "/x/models/vgg_fcn8s/3/model.onnx",
                              "--distill-weight", "0.25", "--distill-temperature", "2"))
        self.assertEqual(card.distillation(cfg), ", times 0.75, plus 0.25 × distillation from "
                         "`vgg_fcn8s/3/model.onnx` (temperature 2, on the same cells)")
        self.assertEqual(card.distillation(dict(cfg, teacher="")), "")

    def test_a_teacher_of_another_encoding_is_refused_by_key(self):
        args = train_args(self.data, os.path.join(self.tmp.name, "enc4"), "--encoding", "4",
                          "--iters", "2", "--teacher", self.onnx)
        with self.assertRaisesRegex(ValueError, r"metadata dog\.input_encoding is '2'; this run "
                                                r"needs '4'"):
            train.train(args)

    def test_a_resumed_run_keeps_its_teacher(self):
        run = os.path.join(self.tmp.name, "resumed")
        checkpoint = os.path.join(run, "checkpoint.pt")
        train.train(train_args(self.data, run, "--iters", "2", "--teacher", self.onnx))
        with self.assertRaisesRegex(ValueError, r"trained with --teacher .*model\.onnx'; this "
                                                r"invocation gives ''"):
            train.train(train_args(self.data, run, "--iters", "4", "--resume", checkpoint))
        with self.assertRaisesRegex(ValueError, "trained with --distill-weight 0.5; this "
                                                "invocation gives 0.25"):
            train.train(train_args(self.data, run, "--iters", "4", "--resume", checkpoint,
                                   "--teacher", self.onnx, "--distill-weight", "0.25"))
        _, history = train.train(train_args(self.data, run, "--iters", "4", "--resume",
                                            checkpoint, "--teacher", self.onnx))
        self.assertEqual(history[-1]["iter"], 4)

    def test_a_distillation_weight_out_of_range_is_refused(self):
        args = train_args(self.data, os.path.join(self.tmp.name, "w"), "--teacher", self.onnx,
                          "--distill-weight", "1.5")
        with self.assertRaisesRegex(ValueError, "--distill-weight is 1.5; expected 0..1"):
            train.train(args)


if __name__ == "__main__":
    unittest.main()
