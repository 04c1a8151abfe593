#!/usr/bin/python3
"""Soak test of dogserve (docs/reliability.md, "Soak"); not part of CTest.

Starts dogserve with two CNN fixture models (tests/fixtures/models), token files and a config
file, then runs mixed traffic for --duration seconds (default 1800): every inference RPC with
varied options, bad requests, unknown models, short deadlines and cancellations; streams that
finish, that are cancelled midway, whose channel is dropped, whose deadline passes, with
latest_wins; ListModels, GetModelInfo, health; admin ReloadModel, LoadModel/UnloadModel,
ListLoaded, ReloadConfig, and SIGHUP. Every --sample-s: RSS (/proc/PID/status VmRSS),
dog_stream_active, dog_inflight_requests, dog_queue_depth, dog_model_queue_depth and the
client's open streams.

Bounds (exit status 1 when one is violated):
  - no INTERNAL / UNKNOWN / DATA_LOSS answer, the server alive throughout;
  - after the traffic (plus 10 s): dog_stream_active, in-flight and queue gauges 0;
  - dog_stream_active never above 2 x the stream threads (abandoned streams are released);
  - RSS under traffic never above warm RSS x 1.25 + 16 MiB (warm RSS: median of the samples in
    the second tenth of the run);
  - idle RSS — sampled in a pause of the traffic every --pause-every-s (300) seconds, after the
    server returned freed memory (it trims while idle), and at the end — last <= first +
    max(16 MiB, 10 %): memory still held when nothing is in flight must not grow. (RSS under
    traffic is the allocator's high-water mark and rises in steps; a first run bounded its slope
    and was violated by such steps, docs/reliability.md "Soak".)

  scripts/soak.py                      # 30 minutes
  scripts/soak.py --duration 120       # a short run
"""

import argparse
import json
import os
import random
import shutil
import signal
import statistics
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dogload  # noqa: E402

INFERENCE_TOKEN, ADMIN_TOKEN = "soak-inference-token", "soak-admin-token"
STREAM_THREADS = 3


class Tally:
    def __init__(self):
        self.lock = threading.Lock()
        self.codes = {}  # (what, code) -> n
        self.open_streams = 0
        self.unexpected = []

    def add(self, what, code, expected=None):
        with self.lock:
            self.codes[(what, code)] = self.codes.get((what, code), 0) + 1
            if code in ("INTERNAL", "UNKNOWN", "DATA_LOSS") or (expected and code not in expected):
                if len(self.unexpected) < 50:
                    self.unexpected.append(f"{what}: {code}")

    def streams(self, delta):
        with self.lock:
            self.open_streams += delta


def write_setup(tmp, fixtures):
    repo = os.path.join(tmp, "models")
    for name, fixture, versions in (("orient", "alex_fcn4s_orient", ("1", "2")),
                                    ("seg", "vgg_fcn32s", ("1",))):
        for v in versions:
            os.makedirs(os.path.join(repo, name, v))
            shutil.copy(os.path.join(fixtures, fixture, "model.onnx"),
                        os.path.join(repo, name, v, "model.onnx"))
    with open(os.path.join(tmp, "inference.tokens"), "w") as f:
        f.write(INFERENCE_TOKEN + "\n")
    with open(os.path.join(tmp, "admin.tokens"), "w") as f:
        f.write(ADMIN_TOKEN + "\n")
    config = os.path.join(tmp, "dogserve.yaml")
    with open(config, "w") as f:
        f.write(f"backend: cpu\nworkers: 2\nmodels-dir: {repo}\n"
                f"inference-token-file: {tmp}/inference.tokens\n"
                f"admin-token-file: {tmp}/admin.tokens\n"
                "default-model: orient\nmodels:\n  - name: orient\n    max-batch: 4\n"
                "  - name: seg\n    max-batch: 2\n")
    return config


def run_soak(a, server, tally, stop, gate):
    import grpc
    from dog.v1 import admin_pb2, admin_pb2_grpc, grid_pb2, inference_pb2, inference_pb2_grpc
    import health_check_pb2
    import health_check_pb2_grpc

    md = (("authorization", f"Bearer {INFERENCE_TOKEN}"),)
    admin_md = (("authorization", f"Bearer {ADMIN_TOKEN}"),)
    chan = dogload.channel(server.address)
    grpc.channel_ready_future(chan).result(timeout=30)
    stub = inference_pb2_grpc.DogInferenceStub(chan)
    admin = admin_pb2_grpc.DogAdminStub(chan)
    health = health_check_pb2_grpc.HealthStub(chan)
    grids = [grid_pb2.DogGrid.FromString(g) for g in
             dogload.make_frames(dogload.find_binary(a.build_dir, "dog_make_recording"), 60, 90,
                                 12)]
    big = [grid_pb2.DogGrid.FromString(g) for g in
           dogload.make_frames(dogload.find_binary(a.build_dir, "dog_make_recording"), 200, 200,
                               3)]

    def request(rng):
        r = inference_pb2.InferenceRequest(grid=rng.choice(grids))
        r.compare_with_baseline = rng.random() < 0.3
        r.include_orientation_plane = rng.random() < 0.3
        r.probability_dtype = rng.choice([0, 1, 2, 3])
        r.omit_probability = rng.random() < 0.2
        if rng.random() < 0.2:
            r.decision_threshold = rng.random()
        return r

    def unary_worker(seed):
        rng = random.Random(seed)
        while not stop.is_set():
            gate.wait()
            kind = rng.random()
            rpc = rng.choice(["Segment", "Orient", "Baseline"])
            method = getattr(stub, rpc)
            req = request(rng)
            if rpc == "Segment" and rng.random() < 0.5:
                req.model_name = "seg"
            expected = {"OK"}
            timeout = 10.0
            if kind < 0.05:  # a bad grid
                req.grid.vel_x.data = b"\x00" * 3
                expected = {"INVALID_ARGUMENT"}
            elif kind < 0.08:  # an unknown model or version
                if rpc == "Baseline":
                    req.grid.rows = 0
                    expected = {"INVALID_ARGUMENT"}
                else:
                    req.model_name, req.model_version = "orient", "99"
                    expected = {"NOT_FOUND"}
            elif kind < 0.20:  # a deadline that may pass while queued
                timeout = rng.choice([0.001, 0.003, 0.01])
                expected = {"OK", "DEADLINE_EXCEEDED"}
            elif kind < 0.28:  # a big Baseline frame
                if rpc == "Baseline":
                    req.grid.CopyFrom(rng.choice(big))
            expected |= {"UNAVAILABLE"}  # queue full or a model swapped out at that moment
            if kind >= 0.20 and kind < 0.26 and rpc != "Baseline":
                expected |= {"CANCELLED"}
                fut = method.future(req, timeout=timeout, metadata=md)
                time.sleep(rng.random() * 0.005)
                fut.cancel()
                try:
                    fut.result()
                    code = "OK"
                except grpc.FutureCancelledError:
                    code = "CANCELLED"
                except grpc.RpcError as e:
                    code = e.code().name
                tally.add(f"{rpc} cancelled", code, expected)
                continue
            try:
                method(req, timeout=timeout, metadata=md)
                code = "OK"
            except grpc.RpcError as e:
                code = e.code().name
            tally.add(rpc, code, expected)
            time.sleep(rng.random() * 0.01)

    def stream_worker(seed):
        rng = random.Random(seed)
        while not stop.is_set():
            gate.wait()
            mode = rng.choice(["finish", "finish", "cancel", "drop_channel", "deadline",
                               "latest_wins", "empty"])
            n = 0 if mode == "empty" else rng.randint(1, 40)
            own = dogload.channel(server.address) if mode == "drop_channel" else chan
            own_stub = inference_pb2_grpc.DogInferenceStub(own)

            def frames(n=n, mode=mode):
                for i in range(n):
                    task = rng.choice([1, 2, 3])
                    yield inference_pb2.StreamRequest(sequence=i, task=task,
                                                      request=request(rng),
                                                      latest_wins=mode == "latest_wins")
                    if mode != "latest_wins":
                        time.sleep(rng.random() * 0.01)

            timeout = rng.choice([0.05, 0.2]) if mode == "deadline" else 60
            call = own_stub.Stream(frames(), timeout=timeout, metadata=md)
            tally.streams(+1)
            got = 0
            stop_after = rng.randint(0, max(0, n - 1)) if mode in ("cancel", "drop_channel") else None
            try:
                for response in call:
                    got += 1
                    code = _CODES[response.status.code].name \
                        if response.status.code in _CODES else "UNKNOWN"
                    tally.add("Stream frame", code,
                              {"OK", "ABORTED", "UNAVAILABLE", "DEADLINE_EXCEEDED", "CANCELLED"})
                    if stop_after is not None and got > stop_after:
                        if mode == "cancel":
                            call.cancel()
                        else:
                            own.close()
                        break
                code = call.code().name if mode not in ("cancel", "drop_channel") else "CANCELLED"
            except grpc.RpcError as e:
                code = e.code().name
            except ValueError:  # iterating a closed channel's call
                code = "CANCELLED"
            finally:
                tally.streams(-1)
                if own is not chan:
                    own.close()
            tally.add(f"Stream {mode}", code, {"OK", "CANCELLED", "DEADLINE_EXCEEDED",
                                               "UNAVAILABLE"})

    def meta_worker():
        rng = random.Random(99)
        while not stop.wait(0.2):
            gate.wait()
            try:
                choice = rng.random()
                if choice < 0.4:
                    stub.ListModels(inference_pb2.ListModelsRequest(), timeout=10, metadata=md)
                    tally.add("ListModels", "OK")
                elif choice < 0.8:
                    name = rng.choice(["orient", "seg", "nuss_baseline", "nope"])
                    try:
                        stub.GetModelInfo(inference_pb2.GetModelInfoRequest(name=name),
                                          timeout=10, metadata=md)
                        tally.add("GetModelInfo", "OK")
                    except grpc.RpcError as e:
                        tally.add("GetModelInfo", e.code().name,
                                  {"NOT_FOUND"} if name == "nope" else {"OK", "NOT_FOUND"})
                else:
                    health.Check(health_check_pb2.HealthCheckRequest(service="orient"), timeout=10)
                    tally.add("Health", "OK")
            except grpc.RpcError as e:
                tally.add("meta", e.code().name, {"OK"})

    def admin_worker():
        rng = random.Random(7)
        loaded_v1 = False  # the config serves orient's newest version (2); 1 comes and goes
        tick = 0
        while not stop.wait(a.admin_period_s):
            gate.wait()
            tick += 1
            try:
                if tick % 6 == 0:
                    admin.ReloadModel(admin_pb2.ReloadModelRequest(name="orient"), timeout=120,
                                      metadata=admin_md)
                    tally.add("ReloadModel", "OK")
                elif tick % 6 == 2:
                    if loaded_v1:
                        admin.UnloadModel(admin_pb2.UnloadModelRequest(name="orient", version="1"),
                                          timeout=120, metadata=admin_md)
                        tally.add("UnloadModel", "OK")
                    else:
                        admin.LoadModel(admin_pb2.LoadModelRequest(name="orient", version="1"),
                                        timeout=120, metadata=admin_md)
                        tally.add("LoadModel", "OK")
                    loaded_v1 = not loaded_v1
                elif tick % 12 == 4:
                    server.signal(signal.SIGHUP)
                    tally.add("SIGHUP", "sent")
                elif tick % 12 == 10:
                    admin.ReloadConfig(admin_pb2.ReloadConfigRequest(), timeout=120,
                                       metadata=admin_md)
                    tally.add("ReloadConfig", "OK")
                else:
                    admin.ListLoaded(admin_pb2.ListLoadedRequest(), timeout=30, metadata=admin_md)
                    tally.add("ListLoaded", "OK")
                # A wrong token now and then: refused, counted, nothing else.
                if rng.random() < 0.3:
                    try:
                        admin.ListLoaded(admin_pb2.ListLoadedRequest(), timeout=10, metadata=md)
                        tally.add("admin with inference token", "OK", {"PERMISSION_DENIED"})
                    except grpc.RpcError as e:
                        tally.add("admin with inference token", e.code().name,
                                  {"PERMISSION_DENIED"})
            except grpc.RpcError as e:
                tally.add("admin", e.code().name, {"OK"})

    threads = [threading.Thread(target=unary_worker, args=(i,), daemon=True) for i in range(3)]
    threads += [threading.Thread(target=stream_worker, args=(100 + i,), daemon=True)
                for i in range(STREAM_THREADS)]
    threads += [threading.Thread(target=meta_worker, daemon=True),
                threading.Thread(target=admin_worker, daemon=True)]
    for t in threads:
        t.start()
    return threads, chan


_CODES = {c.value[0]: c for c in __import__("grpc").StatusCode}


def pause(server, gate, settle_s=8.0):
    """Stops the traffic until nothing is in flight, waits `settle_s` (the server trims freed
    memory every 5 s while idle) and returns (monotonic time, RSS MiB); then resumes."""
    gate.clear()
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            m = dogload.scrape(server.metrics_url)
            if dogload.gauge(m, "dog_inflight_requests") == 0:
                break
            time.sleep(0.2)
        time.sleep(settle_s)
        return time.monotonic(), dogload.rss_mib(server.pid)
    finally:
        gate.set()


def slope_mib_per_hour(points):
    if len(points) < 3:
        return 0.0
    ts = [t for t, _ in points]
    vs = [v for _, v in points]
    mt, mv = statistics.fmean(ts), statistics.fmean(vs)
    den = sum((t - mt) ** 2 for t in ts)
    return 0.0 if den == 0 else sum((t - mt) * (v - mv) for t, v in zip(ts, vs)) / den * 3600.0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build-dir", default=os.path.join(dogload.REPO, "build"))
    p.add_argument("--fixtures", default=os.path.join(dogload.REPO, "tests", "fixtures", "models"))
    p.add_argument("--duration", type=float, default=1800.0)
    p.add_argument("--sample-s", type=float, default=10.0)
    p.add_argument("--pause-every-s", type=float, default=300.0,
                   help="pause the traffic this often to sample the idle (trimmed) RSS; 0: never")
    p.add_argument("--admin-period-s", type=float, default=5.0,
                   help="seconds between admin operations (reloads, SIGHUP, load/unload)")
    p.add_argument("--json", help="write the samples and figures to this file")
    a = p.parse_args()
    dogload.setup_imports(a.build_dir)
    tmp = tempfile.mkdtemp(prefix="dog_soak_")
    config = write_setup(tmp, a.fixtures)
    server = dogload.Server(dogload.find_binary(a.build_dir, "dogserve"),
                            ["--config", config]).start()
    tally, stop, gate = Tally(), threading.Event(), threading.Event()
    gate.set()
    samples = []  # (t_s, rss_mib, stream_active, inflight, queue, model_queue, client_streams)
    idle = []  # (t_s, rss_mib) in the pauses, after the server trimmed its freed memory
    start = time.monotonic()
    dead = False
    try:
        threads, chan = run_soak(a, server, tally, stop, gate)
        next_pause = a.pause_every_s
        while time.monotonic() - start < a.duration:
            if a.pause_every_s > 0 and time.monotonic() - start >= next_pause:
                idle.append(pause(server, gate))
                next_pause += a.pause_every_s
                print(f"t={idle[-1][0] - start:7.0f} s  idle RSS {idle[-1][1]:7.1f} MiB (paused)",
                      flush=True)
            time.sleep(min(a.sample_s, max(0.0, a.duration - (time.monotonic() - start))))
            if not server.alive():
                dead = True
                break
            m = dogload.scrape(server.metrics_url)
            s = (time.monotonic() - start, dogload.rss_mib(server.pid),
                 dogload.gauge(m, "dog_stream_active"), dogload.gauge(m, "dog_inflight_requests"),
                 dogload.gauge(m, "dog_queue_depth"), dogload.gauge(m, "dog_model_queue_depth"),
                 tally.open_streams)
            samples.append(s)
            print(f"t={s[0]:7.0f} s  RSS {s[1]:7.1f} MiB  streams {s[2]:.0f} (client {s[6]})  "
                  f"in-flight {s[3]:.0f}  queue {s[4]:.0f}  model queue {s[5]:.0f}", flush=True)
        stop.set()
        for t in threads:
            t.join(120)
        chan.close()
        time.sleep(10.0)
        alive_at_end = server.alive() and not dead
        m = dogload.scrape(server.metrics_url) if alive_at_end else {}
        if alive_at_end:
            idle.append((time.monotonic(), dogload.rss_mib(server.pid)))
        end = (time.monotonic() - start, dogload.rss_mib(server.pid) if alive_at_end else 0,
               dogload.gauge(m, "dog_stream_active"), dogload.gauge(m, "dog_inflight_requests"),
               dogload.gauge(m, "dog_queue_depth"), dogload.gauge(m, "dog_model_queue_depth"),
               tally.open_streams)
        served = {k: v for k, v in m.items() if k.startswith("dog_requests_total")}
    finally:
        code = server.stop()
        shutil.rmtree(tmp, ignore_errors=True)

    n = len(samples)
    if n == 0:
        samples.append((0.0, float("nan"), 0, 0, 0, 0, 0))
        n = 1
    warm = [s[1] for s in samples[n // 10: max(n // 10 + 1, n // 5)]]
    warm_rss = statistics.median(warm)
    max_rss = max(s[1] for s in samples)
    max_streams = max(s[2] for s in samples)
    rss_bound = warm_rss * 1.25 + 16.0
    idle_first = idle[0][1] if idle else float("nan")
    idle_last = idle[-1][1] if idle else float("nan")
    idle_bound = idle_first + max(16.0, 0.10 * idle_first)
    slope = slope_mib_per_hour([(t - start, v) for t, v in idle])
    total = sum(v for (what, c), v in tally.codes.items() if c != "sent")
    checks = [
        ("no INTERNAL/UNKNOWN/unexpected code", "; ".join(tally.unexpected[:5]) or "none",
         not tally.unexpected),
        ("server alive, clean exit", f"alive {alive_at_end}, exit {code}",
         alive_at_end and code == 0),
        ("gauges 0 at the end", f"streams {end[2]:.0f}, in-flight {end[3]:.0f}, "
                                f"queue {end[4]:.0f}, model queue {end[5]:.0f}",
         end[2] == end[3] == end[4] == end[5] == 0),
        (f"dog_stream_active <= {2 * STREAM_THREADS}", f"max {max_streams:.0f}",
         max_streams <= 2 * STREAM_THREADS),
        ("RSS under traffic <= warm x 1.25 + 16 MiB", f"max {max_rss:.1f} <= {rss_bound:.1f} MiB",
         max_rss <= rss_bound),
        ("idle RSS: last <= first + max(16 MiB, 10 %)",
         f"{idle_last:.1f} <= {idle_bound:.1f} MiB ({len(idle)} pauses, slope {slope:.1f} MiB/h)",
         len(idle) >= 2 and idle_last <= idle_bound),
    ]
    print()
    rows = sorted(((what, c, v) for (what, c), v in tally.codes.items()), key=lambda x: -x[2])
    print(dogload.table(rows, ["call", "code", "count"]))
    print()
    rss = [s[1] for s in samples]
    print(dogload.table([
        ("duration", f"{a.duration:.0f} s, {n} samples every {a.sample_s:g} s"),
        ("client calls and stream frames", str(total)),
        ("server-counted requests", f"{sum(served.values()):.0f}"),
        ("RSS under traffic: warm / min / max", f"{warm_rss:.1f} / {min(rss):.1f} / "
                                               f"{max(rss):.1f} MiB"),
        ("idle RSS per pause (trimmed)", " / ".join(f"{v:.1f}" for _, v in idle) + " MiB"),
        ("dog_stream_active max / end", f"{max_streams:.0f} / {end[2]:.0f}"),
    ], ["figure", "value"]))
    print()
    print(dogload.table([(nm, v, "ok" if g else "VIOLATED") for nm, v, g in checks],
                        ["bound", "measured", "result"]))
    if not (alive_at_end and code == 0):
        print("\ndogserve's last output lines:\n" + "".join(server.output[-40:]), file=sys.stderr)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"samples": samples, "end": end, "idle": [(t - start, v) for t, v in idle],
                       "codes": {f"{w} {c}": v for (w, c), v in tally.codes.items()},
                       "checks": {nm: [v, g] for nm, v, g in checks}, "warm_rss": warm_rss,
                       "slope_mib_per_hour": slope}, f, indent=1)
    return 0 if all(g for _, _, g in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
