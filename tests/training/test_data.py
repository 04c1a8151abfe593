"""The dataset reader: splits over several dataset directories, items, crops and padding."""
import json
import os
import tempfile
import unittest

import numpy as np

import shards
from dogtrain import channels as ch
from dogtrain import data, encoding


class ShardObjectsTest(unittest.TestCase):
    def test_objects_json_is_optional_and_must_cover_every_frame(self):
        with tempfile.TemporaryDirectory() as root:
            shards.write_dataset(root, frames=2)
            (shard,) = data.open_split(root, "test")
            self.assertIsNone(shard.objects)
            car = {"id": 1, "class": "car", "moving": True, "speed_mps": 5.0,
                   "footprint_cells": [[1, 1], [1, 3], [3, 3], [3, 1]]}
            path = os.path.join(shard.folder, "objects.json")
            with open(path, "w", encoding="utf-8") as f:
                json.dump({"frames": [{"frame_index": 0, "objects": [car]},
                                      {"frame_index": 1, "objects": []}]}, f)
            (shard,) = data.open_split(root, "test")
            self.assertEqual(shard.objects, [[car], []])
            with open(path, "w", encoding="utf-8") as f:
                json.dump({"frames": [{"frame_index": 0, "objects": []}]}, f)
            (shard,) = data.open_split(root, "test")
            with self.assertRaisesRegex(ValueError, "1 frames, expected 2"):
                shard.objects


class DataTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.a = os.path.join(self.tmp.name, "a")
        self.b = os.path.join(self.tmp.name, "b")
        shards.write_dataset(self.a, rows=40, cols=72, frames=3, seed=1)
        shards.write_dataset(self.b, rows=40, cols=72, frames=2, seed=2)

    def tearDown(self):
        self.tmp.cleanup()

    def test_splits_over_several_directories_are_their_union(self):
        union = data.open_splits([self.a, self.b], ["train"])
        self.assertEqual(sum(len(s) for s in union), 5)
        self.assertEqual(sorted(s.folder for s in union),
                         sorted([os.path.join(self.a, "train-demo"),
                                 os.path.join(self.b, "train-demo")]))
        with self.assertRaisesRegex(ValueError, "no recording in split 'auto'"):
            data.open_splits([self.a, self.b], ["train", "auto"])

    def test_full_frame_item_is_encoded_padded_and_aligned(self):
        ds = data.DogDataset(data.open_split(self.a, "test"), combination=2, range_t=20.0)
        item = ds[1]
        self.assertEqual(tuple(item["input"].shape), (3, 64, 96))  # padded to the stride 32
        shard = ds.shards[0]
        planes = np.asarray(shard.planes[1], np.float32)
        want = encoding.encode(planes, 2, 20.0, True)
        np.testing.assert_array_equal(item["input"][:, :40, :72].numpy(), want)
        unknown = 128.0 / 255.0  # BetP 0.5 and zero normalised velocity, 8-bit
        np.testing.assert_allclose(item["input"][:, 40:, :].numpy(), unknown, rtol=0, atol=1e-7)
        np.testing.assert_allclose(item["input"][:, :, 72:].numpy(), unknown, rtol=0, atol=1e-7)
        labels = np.asarray(shard.labels[1])
        np.testing.assert_array_equal(item["target"][:40, :72].numpy(), labels == ch.DYNAMIC)
        self.assertFalse(item["occupied"][40:, :].any())
        self.assertEqual(item["scenario"], "demo")

    def test_crops_are_windows_of_the_frame(self):
        ds = data.DogDataset(data.open_split(self.a, "train"), crop=32, seed=4)
        full = data.DogDataset(data.open_split(self.a, "train"))
        for index in range(len(ds)):
            crop, frame = ds[index], full[index]
            x, big = crop["input"].numpy(), frame["input"].numpy()
            hits = [(r, c) for r in range(40 - 32 + 1) for c in range(72 - 32 + 1)
                    if np.array_equal(big[:, r:r + 32, c:c + 32], x)]
            self.assertTrue(hits, f"item {index}: the crop is no window of the frame")
            r, c = hits[0]
            np.testing.assert_array_equal(crop["target"].numpy(),
                                          frame["target"].numpy()[r:r + 32, c:c + 32])


if __name__ == "__main__":
    unittest.main()
