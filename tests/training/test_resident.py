"""Batches assembled on the device (dogtrain.resident) against DogDataset's CPU items."""
import tempfile
import unittest

import numpy as np
import torch

import shards
from dogtrain import channels as ch
from dogtrain import data, resident


class ResidentFramesTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        shards.write_dataset(self.tmp.name, rows=70, cols=90, frames=4, seed=3)
        self.shards = data.open_split(self.tmp.name, "train")

    def tearDown(self):
        self.tmp.cleanup()

    def assert_batch_matches_dataset(self, rotate, combination):
        frames = resident.ResidentFrames(self.shards, "cpu", combination, 20.0, crop=64,
                                         rotate=rotate, seed=5)
        ds = data.DogDataset(self.shards, combination, 20.0, crop=64, rotate=rotate)
        picks = (torch.tensor([0, 3, 1, 2, 0]), torch.tensor([0, 4, 9, 22, 35]),
                 torch.tensor([0, 6, 3, 1, 6]), torch.tensor([26, 0, 13, 7, 2]))
        got = frames.assemble(*picks)
        for b, (f, a, r0, c0) in enumerate(zip(*(p.tolist() for p in picks))):
            want = ds.sample(0, f, ds.angles[a] if rotate else None, (r0, c0, 64, 64))
            for key in ("target", "dynamic", "occupied"):
                np.testing.assert_array_equal(got[key][b].numpy(), want[key].numpy(),
                                              err_msg=f"{key} of sample {b}")
            np.testing.assert_allclose(got["heading"][b].numpy(), want["heading"].numpy(),
                                       atol=2e-3, err_msg=f"heading of sample {b}")
            # One 8-bit step at most, where float32 and float64 roundings meet at a half.
            diff = np.abs(got["input"][b].numpy() - want["input"].numpy())
            self.assertLessEqual(float(diff.max()), 1 / 255 + 1e-6, f"input of sample {b}")
            self.assertLess(float((diff > 1e-6).mean()), 1e-3, f"input of sample {b}")
        return got

    def test_rotated_crops_equal_the_dataset_items(self):
        got = self.assert_batch_matches_dataset(rotate=True, combination=2)
        self.assertGreater(int(got["dynamic"].sum()), 0)  # the crops hold moving boxes

    def test_plain_crops_equal_the_dataset_items(self):
        self.assert_batch_matches_dataset(rotate=False, combination=2)

    def test_every_encoding_matches(self):
        for combination in (1, 3, 4, 5):
            with self.subTest(combination=combination):
                self.assert_batch_matches_dataset(rotate=True, combination=combination)

    def test_rotated_velocity_points_the_new_way(self):
        frames = resident.ResidentFrames(self.shards, "cpu", 2, 20.0, crop=64, rotate=True)
        # A frame that moves everything along +x, rotated by 90 degrees: +y afterwards.
        frames.planes[:, :, ch.VEL_X], frames.planes[:, :, ch.VEL_Y] = 5.0, 0.0
        frames.planes[:, :, ch.VAR_VX] = frames.planes[:, :, ch.VAR_VY] = 1.0
        batch = frames.assemble(torch.tensor([0]), torch.tensor([9]), torch.tensor([3]),
                                torch.tensor([13]))
        centre = batch["input"][0, :, 32, 32]
        self.assertAlmostEqual(float(centre[1]), 0.5, places=2)  # v_x,norm = 0
        self.assertAlmostEqual(float(centre[2]), round(255 * 25 / 40) / 255, places=5)

    def test_draws_are_seeded_and_cover_each_frame_once_per_epoch(self):
        a = resident.ResidentFrames(self.shards, "cpu", crop=64, seed=7)
        b = resident.ResidentFrames(self.shards, "cpu", crop=64, seed=7)
        first = a.draw(4)
        for x, y in zip(first, b.draw(4)):
            np.testing.assert_array_equal(x.numpy(), y.numpy())
        self.assertEqual(sorted(first[0].tolist()), [0, 1, 2, 3])
        self.assertTrue(all(0 <= r <= 70 - 64 for r in first[2].tolist()))
        self.assertTrue(all(0 <= c <= 90 - 64 for c in first[3].tolist()))
        self.assertEqual(len(list(a.epoch(2))), 2)

    def test_bad_crop_is_refused_naming_the_limit(self):
        with self.assertRaisesRegex(ValueError, "crop: expected a multiple of 32 up to the "
                                                "grid's 70 cells, got 96"):
            resident.ResidentFrames(self.shards, "cpu", crop=96)


if __name__ == "__main__":
    unittest.main()
