#!/usr/bin/env python3
"""`dogctl dataset --encoding 1,2,3,4,5 --range 20,7.5` against training/dogtrain/encoding.py: for
every combination and range, encoding.encode(planes.npy, K, T, discretize=True) * 255 must equal
input_cK_tT.npy exactly (every byte), and the shard must load through dogtrain.data, its
objects.json placing every dynamic cell on a moving object's footprint. Then three
recordings sharded with --threads 3 must give the same files, byte for byte, as --threads 1.

  dataset_encoding_e2e.py --dogctl BIN --make-recording BIN --training DIR
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402

FRAMES, ROWS, COLS = 3, 48, 56
ENCODINGS, RANGES = (1, 2, 3, 4, 5), ("20", "7.5")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--training", required=True, help="folder holding the dogtrain package")
    a = p.parse_args()
    sys.path.insert(0, a.training)
    from dogtrain import data, encoding  # noqa: E402 (needs --training)

    with dog_e2e.temp_dir("dog_e2e_dataset_") as tmp:
        rec = os.path.join(tmp, "rec.dogrec")
        out = os.path.join(tmp, "shards")
        dog_e2e.run([a.make_recording, "--out", rec, "--frames", str(FRAMES), "--rows", str(ROWS),
                     "--cols", str(COLS), "--seed", "9"])
        dog_e2e.run([a.dogctl, "dataset", rec, "--split", "test", "--out", out, "--encoding",
                     ",".join(map(str, ENCODINGS)), "--range", ",".join(RANGES)], timeout_s=60)
        (shard,) = data.open_split(out, "test")
        planes = np.asarray(shard.planes)
        assert planes.dtype == np.float16 and planes.shape == (FRAMES, 7, ROWS, COLS), (
            planes.dtype, planes.shape)
        checked = 0
        for k in ENCODINGS:
            for t in RANGES:
                name = f"input_c{k}_t{t}.npy"
                path = os.path.join(shard.folder, name)
                if not os.path.exists(path):
                    names = sorted(n for n in os.listdir(shard.folder) if n.startswith("input_"))
                    raise AssertionError(f"{name} not written; the shard has {names}")
                cpp = np.load(path)
                assert cpp.dtype == np.uint8 and cpp.shape == (FRAMES, 3, ROWS, COLS), (
                    name, cpp.dtype, cpp.shape)
                py = np.rint(encoding.encode(planes.astype(np.float32), k, float(t), True) * 255)
                diff = np.argwhere(cpp != py.astype(np.uint8))
                assert len(diff) == 0, (
                    f"{name}: {len(diff)} values differ from dogtrain.encoding, first at "
                    f"{tuple(diff[0])}: C++ {cpp[tuple(diff[0])]} vs Python "
                    f"{int(py[tuple(diff[0])])}")
                assert len(np.unique(cpp)) > 2, f"{name}: degenerate encoding"
                checked += 1
        print(f"{checked} encoded inputs equal dogtrain.encoding byte for byte")

        # objects.json: every frame's ground-truth objects, footprints in cell coordinates; each
        # dynamic cell lies on a moving object's footprint (within one cell).
        from dogtrain import error_analysis  # noqa: E402
        objects = shard.objects
        assert objects is not None and len(objects) == FRAMES, objects
        labels = np.asarray(shard.labels)
        for i, frame in enumerate(objects):
            moving = [o for o in frame if o["moving"]]
            assert moving and all(o["class"] == "car" and o["speed_mps"] > 0 for o in moving), frame
            for r, c in np.argwhere(labels[i] == 2):
                d = min(error_analysis.polygon_distance((r, c), o["footprint_cells"])
                        for o in moving)
                assert d <= 1.0, f"frame {i}: dynamic cell ({r}, {c}) is {d:.2f} cells from " \
                    f"every moving footprint"
        print(f"objects.json: {sum(map(len, objects))} objects over {FRAMES} frames, every "
              "dynamic cell on a moving footprint")

        recs = [os.path.join(tmp, f"r{k}.dogrec") for k in range(3)]
        for k, path in enumerate(recs):
            dog_e2e.run([a.make_recording, "--out", path, "--frames", str(FRAMES), "--rows",
                         str(ROWS), "--cols", str(COLS), "--seed", str(20 + k)])
        outs = {}
        for threads in (1, 3):
            outs[threads] = os.path.join(tmp, f"threads{threads}")
            dog_e2e.run([a.dogctl, "dataset", *recs, "--split", "train", "--out",
                         outs[threads], "--encoding", "2", "--threads", str(threads)],
                        timeout_s=60)
        files = sorted(os.path.relpath(os.path.join(d, f), outs[1])
                       for d, _, fs in os.walk(outs[1]) for f in fs)
        assert len(files) == 1 + 3 * 7, files  # manifest + per shard 4 arrays, input, meta, objects
        for rel in files:
            with open(os.path.join(outs[1], rel), "rb") as x, \
                    open(os.path.join(outs[3], rel), "rb") as y:
                assert x.read() == y.read(), f"{rel} differs between --threads 1 and 3"
        print(f"--threads 3 wrote the same {len(files)} files as --threads 1")


if __name__ == "__main__":
    main()
