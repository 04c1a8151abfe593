"""Training runs cut into slices (--stop-after-s / --resume) and on device-resident frames."""
import os
import tempfile
import unittest

import torch

import shards
from tiny_run import train_args
from dogtrain import train


class SlicedTrainingTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.data = os.path.join(self.tmp.name, "data")
        shards.write_dataset(self.data, rows=64, cols=64, frames=4)
        self.run_dir = os.path.join(self.tmp.name, "run")
        self.checkpoint = os.path.join(self.run_dir, "checkpoint.pt")

    def tearDown(self):
        self.tmp.cleanup()

    def test_resume_continues_iterations_history_and_optimizer(self):
        train.train(train_args(self.data, self.run_dir, "--iters", "4"))
        first = torch.load(self.checkpoint)
        self.assertTrue(first["finished"])
        self.assertEqual(first["config"]["iterations_done"], 4)
        _, history = train.train(train_args(self.data, self.run_dir, "--iters", "8", "--resume",
                                      self.checkpoint))
        self.assertEqual([h["iter"] for h in history], [2, 4, 6, 8])
        second = torch.load(self.checkpoint)
        self.assertEqual(second["config"]["iterations_done"], 8)
        self.assertGreater(second["config"]["training_seconds"],
                           first["config"]["training_seconds"])
        self.assertEqual(second["config"]["seed"], first["config"]["seed"])
        # Adam's step count went on from the first slice's.
        steps = [s["step"] for s in second["optimizer"]["state"].values()]
        self.assertTrue(all(int(s) == 8 for s in steps), steps)
        self.assertFalse(torch.equal(first["model"]["sin_head.score_fr.weight"],
                                     second["model"]["sin_head.score_fr.weight"]))

    def test_stop_after_leaves_a_resumable_unfinished_checkpoint(self):
        train.train(train_args(self.data, self.run_dir, "--iters", "1000", "--stop-after-s", "1e-9"))
        state = torch.load(self.checkpoint)
        self.assertFalse(state["finished"])
        self.assertLess(state["config"]["iterations_done"], 1000)

    def test_resume_refuses_a_checkpoint_without_optimizer_state(self):
        train.train(train_args(self.data, self.run_dir, "--iters", "2"))
        state = torch.load(self.checkpoint)
        del state["optimizer"]
        old = os.path.join(self.tmp.name, "old.pt")
        torch.save(state, old)
        with self.assertRaisesRegex(ValueError, "no optimizer state"):
            train.train(train_args(self.data, self.run_dir, "--iters", "4", "--resume", old))

    def test_resident_frames_train(self):
        _, history = train.train(train_args(self.data, self.run_dir, "--iters", "4", "--resident"))
        self.assertEqual([h["iter"] for h in history], [2, 4])
        self.assertTrue(all(h["loss"] > 0 for h in history))
        self.assertTrue(torch.load(self.checkpoint)["config"]["resident"])


if __name__ == "__main__":
    unittest.main()
