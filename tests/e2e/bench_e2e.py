#!/usr/bin/env python3
"""`dogctl bench` against dogserve: a short closed-loop sweep (concurrency 1,2; 100 ms windows)
from a recording, unary, writing table, CSV, JSON and PNG.

Checks the CSV header (perf_analyzer's column names, in order, then dogctl's extras), one row per
step with consistent numbers, the JSON against schemas/bench_report.schema.json and against the
CSV, the PNG, and that the table lists both steps without errors. Then the other modes:
  * open loop (`--request-rate 20,40`, Poisson) over one `--stream`: one step per rate, the
    measured throughput within 0.5-1.5x the offered rate, no errors, mode "stream";
  * `--replay-timing`: 6 frames 200 ms apart take at least 1 s, none misses a generous deadline,
    every frame misses an impossible one (and they are listed), the JSON counts agree;
  * `--shared-memory` (unary calls and `--stream`) against a server started with
    `--shared-memory true`: every call answered,
    the planes in shared memory and a request of a few hundred bytes; refused with the server's
    reason by a server without it.

  bench_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN
"""

import argparse
import csv
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402
import dog_schemas  # noqa: E402

CSV_HEADER = ["Concurrency", "Inferences/Second", "Client Send", "Network+Server Send/Recv",
              "Server Queue", "Server Compute Input", "Server Compute Infer",
              "Server Compute Output", "Client Recv", "p50 latency", "p90 latency",
              "p95 latency", "p99 latency", "Avg latency", "Max latency", "Server Total",
              "Requests", "Errors", "Stable"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_bench_") as tmp:
        rec = os.path.join(tmp, "input.dogrec")
        dog_e2e.run([a.make_recording, "--out", rec, "--frames", "4", "--rows", "64", "--cols",
                     "64", "--seed", "5"])
        files = {k: os.path.join(tmp, f"bench.{k}") for k in ("csv", "json", "png")}
        with dog_e2e.DogServe(a.dogserve) as server:
            proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task",
                                "baseline", "--concurrency", "1,2", "--warmup-s", "0.1",
                                "--window-ms", "100", "--stability-windows", "2",
                                "--max-windows", "4", "--csv", files["csv"], "--json",
                                files["json"], "--plot", files["png"]], timeout_s=60)
        print(proc.stdout, end="")
        table = [l.split() for l in proc.stdout.splitlines()]
        steps = [row for row in table if row[:1] == ["conc"]]
        assert [s[1] for s in steps] == ["1", "2"], proc.stdout
        assert all(s[-1] == "-" for s in steps), f"errors in the table:\n{proc.stdout}"

        with open(files["csv"], newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        assert rows[0] == CSV_HEADER, f"CSV header\n  got      {rows[0]}\n  expected {CSV_HEADER}"
        assert len(rows) == 3, rows
        records = [dict(zip(CSV_HEADER, r)) for r in rows[1:]]
        assert [r["Concurrency"] for r in records] == ["1", "2"], records
        for r in records:
            assert float(r["Inferences/Second"]) > 0, r
            assert int(r["Requests"]) > 0 and int(r["Errors"]) == 0, r
            p = [float(r[f"p{q} latency"]) for q in (50, 90, 95, 99)] + [float(r["Max latency"])]
            assert p == sorted(p) and p[0] > 0, f"percentiles not ordered: {p}"
            assert r["Stable"] in ("0", "1"), r

        report = dog_schemas.validate_file(files["json"], "bench_report.schema.json")
        assert report["mode"] == "unary" and report["task"] == "baseline", report
        assert report["connections"] == 1, report
        for step, r in zip(report["steps"], records):
            assert step["concurrency"] == int(r["Concurrency"]), (step, r)
            assert step["requests"] == int(r["Requests"]), (step, r)
            assert abs(step["throughput_per_s"] - float(r["Inferences/Second"])) < 0.01, (step, r)
            assert abs(step["latency_us"]["p99"] - float(r["p99 latency"])) <= 1.0, (step, r)
            assert step["server_us"]["total"] > 0, step
        broken = dict(report, steps=[dict(report["steps"][0], latency_us={"p50": -1})])
        dog_schemas.assert_rejected(broken, "bench_report.schema.json", "a negative latency")

        width, height, _ = dog_e2e.read_png_rgb(files["png"])
        assert width >= 200 and height >= 150, (width, height)

        assert report["plane_dtype"] == "recorded", report["plane_dtype"]
        assert report["probability_dtype"] == "uint8", report["probability_dtype"]
        assert all(s["response_bytes"] >= 64 * 64 for s in report["steps"]), report["steps"]
        plane_encodings(a, tmp, rec)
        over_several_connections(a, tmp, rec)
        open_loop_over_a_stream(a, tmp, rec)
        replay_at_original_timing(a, tmp)
        through_shared_memory(a, tmp, rec)


def through_shared_memory(a, tmp, rec):
    out = os.path.join(tmp, "shm.json")
    for mode in ([], ["--stream"]):  # unary calls, then frames of one Stream
        with dog_e2e.DogServe(a.dogserve, ["--shared-memory", "true"]) as server:
            proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task",
                                "baseline", "--plane-dtype", "uint8", "--shared-memory",
                                "--concurrency", "1,3", "--warmup-s", "0.1", "--window-ms", "100",
                                "--stability-windows", "1", "--max-windows", "2", "--json", out]
                               + mode, timeout_s=60)
        assert "in shared memory" in proc.stdout, proc.stdout
        report = dog_schemas.validate_file(out, "bench_report.schema.json")
        assert report["mode"] == ("stream" if mode else "unary"), report
        assert report["shared_memory"] is True, report
        assert report["shared_memory_plane_bytes"] == 7 * 64 * 64, report
        assert report["request_bytes"] < 1024, report["request_bytes"]
        for step in report["steps"]:
            assert step["requests"] > 0 and step["ok"] == step["requests"], (mode, step)
            # The labels are in the region: the gRPC answer carries the objects and timings only.
            assert step["response_bytes"] < 64 * 64, (mode, step["response_bytes"])
    with dog_e2e.DogServe(a.dogserve) as server:
        proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address,
                            "--shared-memory", "--warmup-s", "0.1", "--window-ms", "100"],
                           timeout_s=60, check=False)
    assert proc.returncode != 0, proc.stdout
    assert "shared memory is off on this server" in proc.stderr, proc.stderr


def over_several_connections(a, tmp, rec):
    """--connections 3: every call answered, the report says over how many connections."""
    out = os.path.join(tmp, "connections.json")
    with dog_e2e.DogServe(a.dogserve) as server:
        dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task", "baseline",
                     "--concurrency", "6", "--connections", "3", "--warmup-s", "0.1",
                     "--window-ms", "100", "--stability-windows", "1", "--max-windows", "2",
                     "--json", out], timeout_s=60)
    report = dog_schemas.validate_file(out, "bench_report.schema.json")
    assert report["connections"] == 3, report
    step = report["steps"][0]
    assert step["requests"] > 0 and step["ok"] == step["requests"], step


def plane_encodings(a, tmp, rec):
    """--plane-dtype re-encodes the recording's planes (UINT8: 1 byte per cell instead of 4) and
    the report states the bytes per frame on the wire, both ways."""
    reports = {}
    with dog_e2e.DogServe(a.dogserve) as server:
        for planes in ("float32", "uint8"):
            out = os.path.join(tmp, f"wire_{planes}.json")
            proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task",
                                "baseline", "--plane-dtype", planes, "--probability-dtype",
                                "float16", "--warmup-s", "0.1", "--window-ms", "100",
                                "--stability-windows", "1", "--max-windows", "1", "--json", out],
                               timeout_s=60)
            assert f"({planes} planes)" in proc.stdout, proc.stdout
            reports[planes] = dog_schemas.validate_file(out, "bench_report.schema.json")
    f32, u8 = reports["float32"], reports["uint8"]
    assert (f32["plane_dtype"], u8["plane_dtype"]) == ("float32", "uint8"), (f32, u8)
    assert u8["probability_dtype"] == "float16", u8
    cells = 64 * 64
    # 7 planes: 4 bytes per cell as float32, 1 as uint8 (plus the per-plane scale and offset).
    assert 7 * 4 * cells <= f32["request_bytes"] < 7 * 4 * cells + 1024, f32["request_bytes"]
    assert 7 * cells <= u8["request_bytes"] < 7 * cells + 1024, u8["request_bytes"]
    for r in (f32, u8):
        step = r["steps"][0]
        assert not step["errors"] and step["ok"] > 0, step
        # A baseline answer carries the label plane (1 byte per cell) and the objects.
        assert step["response_bytes"] >= cells, step["response_bytes"]


def open_loop_over_a_stream(a, tmp, rec):
    out = os.path.join(tmp, "open.json")
    with dog_e2e.DogServe(a.dogserve) as server:
        proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task",
                            "baseline", "--stream", "--request-rate", "20,40", "--warmup-s",
                            "0.2", "--window-ms", "500", "--stability-windows", "2",
                            "--max-windows", "4", "--json", out], timeout_s=60)
    print(proc.stdout, end="")
    report = dog_schemas.validate_file(out, "bench_report.schema.json")
    assert report["mode"] == "stream", report["mode"]
    assert report["plane_dtype"] == "recorded", report["plane_dtype"]
    assert [s["request_rate"] for s in report["steps"]] == [20, 40], report["steps"]
    for step in report["steps"]:
        rate, got = step["request_rate"], step["throughput_per_s"]
        # Poisson arrivals over ~2 s, on a machine running other tests: generous bounds.
        assert 0.5 * rate <= got <= 1.5 * rate, f"offered {rate}/s, measured {got:.1f}/s"
        assert not step["errors"] and step["ok"] == step["requests"] > 0, step
        assert "concurrency" not in step, step


def replay_at_original_timing(a, tmp):
    rec = os.path.join(tmp, "timed.dogrec")
    dog_e2e.run([a.make_recording, "--out", rec, "--frames", "6", "--rows", "64", "--cols", "64",
                 "--seed", "6", "--period-ms", "200"])
    with dog_e2e.DogServe(a.dogserve) as server:
        runs = {}
        for name, deadline in (("generous", "5000"), ("impossible", "0.1")):
            out = os.path.join(tmp, f"replay_{name}.json")
            proc = dog_e2e.run([a.dogctl, "bench", rec, "--server", server.address, "--task",
                                "baseline", "--replay-timing", "--miss-deadline-ms", deadline,
                                "--json", out], timeout_s=60)
            print(proc.stdout, end="")
            with open(out, encoding="utf-8") as f:
                runs[name] = (proc.stdout, json.load(f))
    text, generous = runs["generous"]
    replay = generous.get("replay", generous)
    assert replay["frames"] == 6, replay
    assert replay["duration_s"] >= 1.0, f"6 frames 200 ms apart replayed in {replay['duration_s']} s"
    assert replay["missed"] == 0 and replay["missed_frames"] == [], replay
    assert "0 missed the 5000.0 ms deadline" in text, text
    text, impossible = runs["impossible"]
    replay = impossible.get("replay", impossible)
    assert replay["missed"] == 6 and replay["missed_frames"] == list(range(6)), replay
    assert "missed frames: 0, 1, 2, 3, 4, 5" in text, text


if __name__ == "__main__":
    main()
