#!/usr/bin/python3
"""Overload test of dogserve (docs/reliability.md, "Overload"); not part of CTest.

Measures, against one dogserve (started here from BUILD/bin/dogserve, or --address):
  1. the unloaded latency: one request at a time (--unloaded-s), p50/p99;
  2. the capacity: the goodput with --concurrency requests outstanding (--capacity-s; refused
     requests are resent after the server's 50 ms retry hint), measured on a server with the
     default queues when --server-arg changes the server (so every setting gets the same load);
  3. the overload: open-loop arrivals at --factor x capacity for --duration s (default 2 x, 60 s);
  4. the recovery: --recovery-s idle.
The started dogserve has --workers 1 by default: on a 2-core machine that leaves a core to this
load generator and to gRPC's own threads. RSS (/proc/PID/status) and dog_inflight_requests,
dog_queue_depth, dog_model_queue_depth are sampled throughout.
Bounds (exit status 1 when one is violated):
  - admitted (OK) requests during the overload: p99 <= --p99-factor (2) x the unloaded p99;
  - every other request is refused with UNAVAILABLE: no other code, no request unanswered;
  - goodput during the overload >= --min-goodput (0.7) x the capacity (no collapse);
  - after the recovery: the gauges are 0 and RSS <= RSS before the overload + max(16 MiB, 10 %);
  - the server is alive throughout.
Exit status 2 when the client could not keep the schedule (the run says nothing then).

  scripts/overload.py                                  # Baseline, 300 x 300 UINT8 frames
  scripts/overload.py --rpc segment --fixture tests/fixtures/models/alex_fcn4s_orient
  scripts/overload.py --server-arg=--max-queue-wait-ms=10          # other server settings
  scripts/overload.py --duration 10 --unloaded-s 3 --capacity-s 5  # a short run
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dogload  # noqa: E402


class Sampler(threading.Thread):
    """RSS and gauges every `interval_s` while running; samples are (t, rss, inflight, queue,
    model_queue)."""

    def __init__(self, server, interval_s=0.5):
        super().__init__(daemon=True)
        self.server, self.interval_s = server, interval_s
        self.samples, self.stop_event, self.dead = [], threading.Event(), False

    def sample(self):
        if not self.server.alive():
            self.dead = True
            return None
        m = dogload.scrape(self.server.metrics_url)
        s = (time.monotonic(), dogload.rss_mib(self.server.pid),
             dogload.gauge(m, "dog_inflight_requests"), dogload.gauge(m, "dog_queue_depth"),
             dogload.gauge(m, "dog_model_queue_depth"))
        self.samples.append(s)
        return s

    def run(self):
        while not self.stop_event.wait(self.interval_s):
            try:
                self.sample()
            except OSError:
                self.dead = not self.server.alive()

    def between(self, t0, t1):
        return [s for s in self.samples if t0 <= s[0] <= t1]


def cpu_list(text):
    """'0', '1,3' or '0-3' -> a set of CPU numbers."""
    cpus = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        cpus.update(range(int(lo), int(hi or lo) + 1))
    return cpus


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build-dir", default=os.path.join(dogload.REPO, "build"))
    p.add_argument("--address", help="target a running dogserve (also --pid, --metrics-url)")
    p.add_argument("--pid", type=int)
    p.add_argument("--metrics-url")
    p.add_argument("--rpc", choices=["baseline", "segment", "orient"], default="baseline")
    p.add_argument("--fixture", help="a model folder (model.onnx) served as model 'cnn'")
    p.add_argument("--model", default="", help="with --address: the CNN to call")
    p.add_argument("--rows", type=int, default=300)
    p.add_argument("--cols", type=int, default=300)
    p.add_argument("--dtype", choices=["float32", "float16", "uint8"], default="uint8")
    p.add_argument("--frames", type=int, default=8, help="distinct frames, sent round-robin")
    p.add_argument("--duration", type=float, default=60.0, help="overload seconds")
    p.add_argument("--factor", type=float, default=2.0, help="overload rate / capacity")
    p.add_argument("--unloaded-s", type=float, default=10.0)
    p.add_argument("--capacity-s", type=float, default=15.0)
    p.add_argument("--capacity", type=float,
                   help="requests/s to take as the capacity instead of measuring it")
    p.add_argument("--concurrency", type=int, default=64,
                   help="closed loop for the capacity (enough to keep every worker busy and "
                        "batches full)")
    p.add_argument("--recovery-s", type=float, default=15.0)
    p.add_argument("--deadline-s", type=float, default=10.0, help="per-request deadline")
    p.add_argument("--p99-factor", type=float, default=2.0)
    p.add_argument("--min-goodput", type=float, default=0.7)
    p.add_argument("--workers", type=int, default=1,
                   help="dogserve --workers; on a 2-core machine 1 leaves a core to the load "
                        "generator and gRPC's own threads (with 2 the client starves under "
                        "overload and cannot keep its schedule)")
    p.add_argument("--server-arg", action="append", default=[],
                   help="extra dogserve argument (repeat; --server-arg=--queue-size=8)")
    p.add_argument("--server-nice", type=int, default=0,
                   help="niceness added to the started dogserve (run the script with `nice -n "
                        "-10` and this 10 to give the load generator the CPU first)")
    p.add_argument("--server-cpus", type=cpu_list, default=None, metavar="LIST",
                   help="CPUs the started dogserve may run on (e.g. 1); with --client-cpus the "
                        "load generator and the server stop competing for the same cores")
    p.add_argument("--client-cpus", type=cpu_list, default=None, metavar="LIST",
                   help="CPUs this script (the load generator) may run on (e.g. 0)")
    p.add_argument("--json", help="write the figures to this file")
    a = p.parse_args()
    if a.client_cpus:
        os.sched_setaffinity(0, a.client_cpus)

    dogload.setup_imports(a.build_dir)
    tmp = tempfile.mkdtemp(prefix="dog_overload_")
    base_args = ["--workers", str(a.workers)]
    model = ""
    if a.fixture:
        os.makedirs(os.path.join(tmp, "models", "cnn", "1"))
        shutil.copy(os.path.join(a.fixture, "model.onnx"),
                    os.path.join(tmp, "models", "cnn", "1", "model.onnx"))
        base_args += ["--backend", "cpu", "--models-dir", os.path.join(tmp, "models"),
                      "--model-scan", "true"]
        model = "cnn"
    binary = None if a.address else dogload.find_binary(a.build_dir, "dogserve")
    try:
        capacity = a.capacity
        if capacity is None and a.server_arg and not a.address:
            # Admission settings change what a closed loop gets through (refused requests back
            # off), not what the machine can compute: the capacity is that of a server with the
            # default queues, so that runs with other settings get the same offered load.
            reference = dogload.Server(binary, base_args, nice=a.server_nice,
                                       cpus=a.server_cpus).start()
            try:
                capacity = measure_capacity(a, reference, model)
            finally:
                reference.stop()
        if a.address:
            server = dogload.Server(None, address=a.address, metrics_url=a.metrics_url,
                                    pid=a.pid)
        else:
            server = dogload.Server(binary, base_args + a.server_arg, nice=a.server_nice,
                                    cpus=a.server_cpus).start()
        try:
            return run(a, server, model, capacity)
        finally:
            if not a.address:
                server.stop()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def setup(a, server, model):
    """(channel, generic method, payloads, rows, cols, model) for `server`."""
    import grpc
    from dog.v1 import inference_pb2, inference_pb2_grpc
    chan = dogload.channel(server.address)
    grpc.channel_ready_future(chan).result(timeout=30)
    rows, cols = a.rows, a.cols
    if a.rpc != "baseline":
        stub = inference_pb2_grpc.DogInferenceStub(chan)
        model = model or a.model or stub.ListModels(inference_pb2.ListModelsRequest(),
                                                    timeout=10).default_model
        info = stub.GetModelInfo(inference_pb2.GetModelInfoRequest(name=model), timeout=10)
        rows, cols = info.rows, info.cols  # a CNN serves one grid size
    grids = dogload.make_frames(dogload.find_binary(a.build_dir, "dog_make_recording"), rows,
                                cols, a.frames)
    payloads = dogload.requests_for(grids, a.dtype, model)
    return chan, dogload.unary_method(chan, a.rpc.capitalize()), payloads, rows, cols, model


def measure_capacity(a, server, model):
    """Goodput with --concurrency requests outstanding (refusals back off 50 ms)."""
    _, method, payloads, _, _, _ = setup(a, server, model)
    dogload.closed_loop(method, payloads, 1, 2.0, a.deadline_s)  # warm-up
    cap_items = dogload.closed_loop(method, payloads, a.concurrency, a.capacity_s,
                                    a.deadline_s).snapshot()
    capacity = sum(1 for x in cap_items if x[2] == "OK") / a.capacity_s
    cap_codes = sorted({x[2] for x in cap_items})
    print(f"capacity: {capacity:.1f} requests/s at concurrency {a.concurrency} on dogserve "
          f"{' '.join(server.args)} (codes {cap_codes}, p99 "
          f"{dogload.percentile(dogload.latencies_ms(cap_items), 99):.1f} ms)")
    return capacity


def run(a, server, model, capacity):
    chan, method, payloads, rows, cols, model = setup(a, server, model)
    sampler = Sampler(server)
    sampler.start()

    print(f"dogserve {server.address} (pid {server.pid}), rpc {a.rpc}{' ' + model if model else ''},"
          f" {rows} x {cols} {a.dtype} frames ({len(payloads[0]) / 1024:.0f} KiB per request)")
    dogload.closed_loop(method, payloads, 1, 2.0, a.deadline_s)  # warm-up
    unloaded = dogload.closed_loop(method, payloads, 1, a.unloaded_s, a.deadline_s).snapshot()
    u_ok = dogload.latencies_ms(unloaded)
    u_p50, u_p99 = dogload.percentile(u_ok, 50), dogload.percentile(u_ok, 99)
    print(f"unloaded: {len(u_ok)} requests, p50 {u_p50:.2f} ms, p99 {u_p99:.2f} ms")

    if capacity is None:
        capacity = measure_capacity(a, server, model)
    time.sleep(3.0)
    before = sampler.sample()
    rss_before = before[1]

    rate = a.factor * capacity
    print(f"overload: {rate:.1f} requests/s ({a.factor:g} x capacity) for {a.duration:g} s ...")
    t_load = time.monotonic()
    from dog.v1 import inference_pb2
    server_ms = []  # the server's own time of each admitted request (StageTiming.total_us)

    def record_server_time(response):
        server_ms.append(inference_pb2.InferenceResponse.FromString(response).timing.total_us
                         / 1000.0)
    results, sent, lag = dogload.open_loop(method, payloads, rate, a.duration, a.deadline_s,
                                           on_ok=record_server_time)
    t_load_end = time.monotonic()
    items = results.snapshot()
    time.sleep(a.recovery_s)
    after = sampler.sample()
    sampler.stop_event.set()
    sampler.join(5)

    codes = {}
    for _, _, c, _ in items:
        codes[c] = codes.get(c, 0) + 1
    ok = dogload.latencies_ms(items)
    refused = dogload.latencies_ms(items, "UNAVAILABLE")
    o_p50, o_p99 = dogload.percentile(ok, 50), dogload.percentile(ok, 99)
    o_p99_send = dogload.percentile(dogload.latencies_ms(items, from_send=True), 99)
    goodput = len(ok) / a.duration
    during = sampler.between(t_load, t_load_end)
    rss_peak = max([s[1] for s in during] + [rss_before])
    q_peak = max([s[3] for s in during] + [0])
    mq_peak = max([s[4] for s in during] + [0])
    infl_peak = max([s[2] for s in during] + [0])
    rss_after = after[1] if after else float("nan")
    rss_bound = rss_before + max(16.0, 0.10 * rss_before)

    checks = [
        ("admitted p99 <= %.3g x unloaded p99" % a.p99_factor,
         f"{o_p99:.2f} ms <= {a.p99_factor * u_p99:.2f} ms", o_p99 <= a.p99_factor * u_p99),
        ("only OK or UNAVAILABLE", ", ".join(f"{k} {v}" for k, v in sorted(codes.items())),
         set(codes) <= {"OK", "UNAVAILABLE"}),
        ("every request answered", f"{len(items)} of {sent}", len(items) == sent),
        ("goodput >= %.2g x capacity" % a.min_goodput,
         f"{goodput:.1f}/s >= {a.min_goodput * capacity:.1f}/s", goodput >= a.min_goodput * capacity),
        ("gauges 0 after recovery",
         f"in-flight {after[2]:.0f}, queue {after[3]:.0f}, model queue {after[4]:.0f}"
         if after else "server gone", bool(after) and after[2] == after[3] == after[4] == 0),
        ("RSS after <= before + max(16 MiB, 10 %)",
         f"{rss_after:.1f} MiB <= {rss_bound:.1f} MiB", rss_after <= rss_bound),
        ("server alive", "yes" if not sampler.dead and server.alive() else "no",
         not sampler.dead and server.alive()),
    ]
    figures = [
        ("unloaded p50 / p99", f"{u_p50:.2f} / {u_p99:.2f} ms"),
        ("capacity", f"{capacity:.1f} req/s (closed loop, concurrency {a.concurrency}"
                     f"{', default queues' if a.server_arg and a.capacity is None else ''})"),
        ("offered", f"{rate:.1f} req/s for {a.duration:g} s = {sent} requests"),
        ("admitted", f"{len(ok)} ({100.0 * len(ok) / max(1, sent):.1f} %), goodput "
                     f"{goodput:.1f} req/s, p50 {o_p50:.2f} ms, p99 {o_p99:.2f} ms"),
        ("admitted p99 from the send", f"{o_p99_send:.2f} ms (without the client's own lag)"),
        ("admitted p99 in the server", f"{dogload.percentile(server_ms, 99):.2f} ms (receipt to "
                                       f"answer, StageTiming.total)"),
        ("refused UNAVAILABLE", f"{len(refused)} ({100.0 * len(refused) / max(1, sent):.1f} %),"
                                f" p99 {dogload.percentile(refused, 99):.2f} ms"),
        ("peaks during overload", f"in-flight {infl_peak:.0f}, worker queue {q_peak:.0f}, "
                                  f"model queue {mq_peak:.0f}"),
        ("RSS before / peak / after", f"{rss_before:.1f} / {rss_peak:.1f} / {rss_after:.1f} MiB"),
        ("client schedule lag (max)", f"{lag * 1000:.1f} ms"),
    ]
    print()
    print(dogload.table(figures, ["figure", "value"]))
    print()
    print(dogload.table([(n, v, "ok" if good else "VIOLATED") for n, v, good in checks],
                        ["bound", "measured", "result"]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"figures": dict(figures), "checks": {n: [v, g] for n, v, g in checks},
                       "codes": codes, "unloaded_p99_ms": u_p99, "admitted_p99_ms": o_p99,
                       "capacity": capacity, "rss_before": rss_before, "rss_after": rss_after,
                       "rss_peak": rss_peak}, f, indent=1)
    if lag > 0.25:
        print(f"the client fell {lag * 1000:.0f} ms behind its schedule: the run is not valid",
              file=sys.stderr)
        return 2
    return 0 if all(good for _, _, good in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
