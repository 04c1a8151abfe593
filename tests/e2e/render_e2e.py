#!/usr/bin/env python3
"""End-to-end: dogctl render turns a recorded frame into a PNG of the right size in the DOG
colour coding (light free space, coloured moving objects, the colour wheel), with and without the
ground-truth overlay; usage and input errors exit 2 and 1 with messages naming the problem.

  render_e2e.py --dogctl BIN --make-recording BIN
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402

ROWS, COLS, SCALE = 64, 80, 3


def is_grey(p):
    return max(p) - min(p) <= 2


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_render_") as tmp:
        recording = os.path.join(tmp, "scene.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", "4", "--rows", str(ROWS),
                     "--cols", str(COLS), "--seed", "5"])
        plain = os.path.join(tmp, "plain.png")
        proc = dog_e2e.run([a.dogctl, "render", recording, "--frame", "3", "--scale", str(SCALE),
                            "--out", plain])
        assert "wrote" in proc.stdout, proc.stdout
        width, height, rows = dog_e2e.read_png_rgb(plain)
        assert (width, height) == (COLS * SCALE, ROWS * SCALE), (width, height)
        pixels = [px for row in rows for px in row]
        light = sum(1 for px in pixels if is_grey(px) and px[0] >= 200)
        coloured = sum(1 for px in pixels if max(px) - min(px) > 60)
        assert light > len(pixels) // 3, f"free space should dominate: {light} light pixels"
        assert coloured > 0, "moving objects should be coloured"

        truth = os.path.join(tmp, "truth.png")
        dog_e2e.run([a.dogctl, "render", recording, "--frame", "3", "--scale", str(SCALE),
                     "--labels", "truth", "--out", truth])
        _, _, truth_rows = dog_e2e.read_png_rgb(truth)
        magenta = sum(1 for row in truth_rows for px in row if px == (255, 0, 255))
        assert magenta > 0, "the ground-truth overlay outlines dynamic cells in magenta"

        # Errors: no results in this recording, a frame beyond the end, a missing flag.
        r = dog_e2e.run([a.dogctl, "render", recording, "--frame", "0", "--labels", "result",
                         "--out", os.path.join(tmp, "x.png")], check=False)
        assert r.returncode == 1 and "no result record" in r.stderr, (r.returncode, r.stderr)
        r = dog_e2e.run([a.dogctl, "render", recording, "--frame", "9",
                         "--out", os.path.join(tmp, "x.png")], check=False)
        assert r.returncode == 1 and "has 4 frames" in r.stderr, (r.returncode, r.stderr)
        r = dog_e2e.run([a.dogctl, "render", recording], check=False)
        assert r.returncode == 2 and "--out" in r.stderr, (r.returncode, r.stderr)
        assert not os.path.exists(os.path.join(tmp, "x.png"))
    print("render_e2e: OK")


if __name__ == "__main__":
    dog_e2e.run_main(main)
