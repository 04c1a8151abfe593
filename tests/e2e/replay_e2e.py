#!/usr/bin/env python3
"""End-to-end: dog_make_recording -> dogserve -> dogctl replay --task baseline --out, then
check_replay_labels proves the served labels equal the offline core baseline bit for bit.

  replay_e2e.py --mode unary|stream --dogserve BIN --dogctl BIN --make-recording BIN
                --checker BIN
"""

import argparse
import os
import re
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402

FRAMES, ROWS, COLS = 12, 96, 128


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--mode", choices=["unary", "stream"], required=True)
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--checker", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_replay_") as tmp:
        recording = os.path.join(tmp, "input.dogrec")
        results = os.path.join(tmp, "results.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", str(FRAMES),
                     "--rows", str(ROWS), "--cols", str(COLS), "--seed", "3"])

        with dog_e2e.DogServe(a.dogserve) as server:
            mode = ["--stream"] if a.mode == "stream" else []

            def replay(path, server_address, *flags):
                return [a.dogctl, "replay", path, "--task", "baseline", "--server",
                        server_address] + list(flags) + mode

            proc = dog_e2e.run(replay(recording, server.address, "--out", results,
                                      "--deadline-ms", "10000"), timeout_s=120)
            out = proc.stdout
            print(out, end="")
            assert f"frames:   {FRAMES} of {FRAMES} ({FRAMES} ok, 0 errors)" in out, out
            assert re.search(r"latency:  p50 [\d.]+ ms  p90 [\d.]+ ms  p99 [\d.]+ ms  max [\d.]+ ms",
                             out), out
            assert re.search(r"rate:     [\d.]+ fps", out), out
            # stderr is not a terminal here: plain progress lines, no carriage returns.
            assert f"replay: {FRAMES}/{FRAMES} frames (100%)" in proc.stderr, proc.stderr
            assert "\r" not in proc.stderr, repr(proc.stderr)
            assert os.path.exists(results), "no --out file"
            assert not os.path.exists(results + ".partial"), "partial file left behind"

            # --rate realtime paces by timestamp_us (100 ms apart): 5 frames take >= 0.4 s.
            short = os.path.join(tmp, "short.dogrec")
            dog_e2e.run([a.make_recording, "--out", short, "--frames", "5", "--rows", "32",
                         "--cols", "32", "--seed", "4"])
            start = time.monotonic()
            proc = dog_e2e.run(replay(short, server.address, "--rate", "realtime"), timeout_s=60)
            took = time.monotonic() - start
            assert took >= 0.4, f"realtime replay of 5 frames took only {took:.3f} s"
            assert "frames:   5 of 5 (5 ok, 0 errors)" in proc.stdout, proc.stdout

            # Unreachable frames are counted by code, and the exit status says so.
            bad = dog_e2e.run(replay(recording, "127.0.0.1:1", "--deadline-ms", "500"),
                              timeout_s=60, check=False)
            assert bad.returncode == 1, (bad.returncode, bad.stdout, bad.stderr)
            if a.mode == "unary":
                assert f"UNAVAILABLE {FRAMES}" in bad.stdout, bad.stdout

        print(dog_e2e.run([a.checker, recording, results, "--expect-frames", str(FRAMES)]).stdout,
              end="")

        # The results file renders with the result overlay.
        png = os.path.join(tmp, "result.png")
        dog_e2e.run([a.dogctl, "render", results, "--frame", "2", "--labels", "result",
                     "--out", png])
        width, height, _ = dog_e2e.read_png_rgb(png)
        assert (width, height) == (COLS * 2, ROWS * 2), (width, height)
    print(f"replay_e2e ({a.mode}): OK")


if __name__ == "__main__":
    dog_e2e.run_main(main)
