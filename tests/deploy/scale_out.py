#!/usr/bin/env python3
"""Scale-out on one machine: three dogserve processes on loopback behind one client target.

dogctl replay sends Baseline frames, paced in real time, through one channel whose target lists
all three servers (ipv4:127.0.0.1:A,127.0.0.1:B,127.0.0.1:C) with gRPC's round_robin policy.
Once every server has answered frames, one is stopped with SIGTERM (graceful drain: health
NOT_SERVING, 0.5 s of shutdown grace in which the client's health watch moves it off that server,
then gRPC shutdown; without the grace a call racing the shutdown came back CANCELLED). Checks:
each server's dog_requests_total shows a share of the load before the stop; the two others keep
answering after it; the stopped one exits 0; the replay ends with every frame OK (exit 0).

  scale_out.py --dogserve BIN --dogctl BIN --make-recording BIN
"""

import argparse
import os
import subprocess
import time

import deploy_util as du
import dog_e2e

FRAMES, PERIOD_MS = 150, 40  # 6 s of frames, paced by timestamp


def answered(server):
    """OK Baseline requests a server reports on /metrics."""
    text = dog_e2e.http_get(server.metrics_url)
    total = 0.0
    for line in text.splitlines():
        if line.startswith("dog_requests_total{") and 'rpc="Baseline"' in line \
                and 'code="OK"' in line:
            total += float(line.rsplit(None, 1)[1])
    return int(total)


def main():
    p = argparse.ArgumentParser()
    for flag in ("dogserve", "dogctl", "make-recording"):
        p.add_argument(f"--{flag}", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_deploy_scale_") as tmp:
        recording = os.path.join(tmp, "frames.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", str(FRAMES), "--rows",
                     "48", "--cols", "48", "--seed", "11", "--period-ms", str(PERIOD_MS)])
        with dog_e2e.DogServe(a.dogserve) as s1, dog_e2e.DogServe(a.dogserve) as s2, \
                dog_e2e.DogServe(a.dogserve, ["--drain-timeout-s", "5",
                                                "--shutdown-grace-s", "0.5"]) as s3:
            servers = [s1, s2, s3]
            target = "ipv4:" + ",".join(s.address for s in servers)
            cmd = [a.dogctl, "replay", recording, "--task", "baseline", "--server", target,
                   "--lb-policy", "round_robin", "--rate", "realtime", "--deadline-ms", "5000"]
            print("running:", " ".join(cmd))
            replay = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                      text=True)
            try:
                # Wait (bounded) until every server has answered some frames, then stop one.
                before = dog_e2e.wait_until(
                    lambda: (lambda c: c if min(c) >= 8 else None)([answered(s) for s in servers]),
                    30, "every server to answer 8 frames", interval_s=0.05)
                print("answered before SIGTERM:", before)
                stop_at = time.monotonic()
                code = s3.stop(timeout_s=20)
                print(f"stopped {s3.address} with SIGTERM in {time.monotonic() - stop_at:.2f} s,"
                      f" exit {code}")
                du.check(code == 0, f"stopped server exited {code}:\n{s3.log()}")
                after_stop = [answered(s) for s in servers[:2]]
                out, err = replay.communicate(timeout=60)
            finally:
                if replay.poll() is None:
                    replay.kill()
                    replay.wait(10)
            final = [answered(s) for s in servers[:2]]
            print(out, end="")
            print("answered at the end (running servers):", final)

            du.check(replay.returncode == 0,
                     f"replay exited {replay.returncode}\n{out}\n{err}")
            du.check(f"frames:   {FRAMES} of {FRAMES} ({FRAMES} ok, 0 errors)" in out,
                     f"not every frame answered OK:\n{out}")
            # Round robin: before the stop the three shares are close (sequential calls rotate).
            du.check(max(before) <= 2 * min(before) + 2, f"uneven spread before stop: {before}")
            # After the stop the remaining two carry the rest of the replay.
            du.check(all(f > b for f, b in zip(final, after_stop)),
                     f"remaining servers did not take over: {after_stop} -> {final}")
            du.check(sum(final) >= FRAMES - before[2] - 8 and sum(final) <= FRAMES - before[2],
                     f"frames lost or doubled: {final} of {FRAMES} (stopped server: {before[2]}+)")
    print("scale_out: load spread over 3 servers, one stopped gracefully, 0 failed requests: OK")


if __name__ == "__main__":
    du.run_main(main)
