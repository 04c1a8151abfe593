"""Shared parts of scripts/overload.py and scripts/soak.py: finding the build, starting dogserve,
frames as serialized requests, open- and closed-loop load over gRPC's generic calls, and sampling
the server's RSS and Prometheus gauges.

Needs Debian's python3-grpcio and python3-protobuf (/usr/bin/python3) and the generated dog.v1
modules (CMake target dog_python_stubs, BUILD/tests/python/gen).
"""

import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
READY_MARK = "dogserve: serving gRPC on"


def setup_imports(build_dir):
    """Makes dog.v1 (generated) and dogclient importable; returns the generated folder."""
    gen = os.path.join(build_dir, "tests", "python", "gen")
    if not os.path.isdir(os.path.join(gen, "dog", "v1")):
        sys.exit(f"no generated Python stubs under {gen}: build them with "
                 f"`cmake --build {build_dir} --target dog_python_stubs`")
    sys.path.insert(0, gen)
    sys.path.insert(0, os.path.join(REPO, "client", "python"))
    return gen


def find_binary(build_dir, name):
    for sub in ("bin", "tests", os.path.join("tests", "util", "make_recording"), ""):
        path = os.path.join(build_dir, sub, name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    sys.exit(f"{name} not found under {build_dir} (build it first)")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A dogserve child process on free loopback ports (or an existing one: pid/address)."""

    def __init__(self, binary, args=(), address=None, metrics_url=None, pid=None, nice=0,
                 cpus=None):
        self.binary, self.args, self.nice, self.cpus = binary, list(args), nice, cpus
        self.address, self.metrics_url, self.pid = address, metrics_url, pid
        self.proc, self.output = None, []
        self._ready = threading.Event()

    def start(self, timeout_s=120):
        port, mport = free_port(), free_port()
        self.address = f"127.0.0.1:{port}"
        self.metrics_url = f"http://127.0.0.1:{mport}/metrics"
        cmd = [self.binary, "--listen", self.address, "--metrics-listen",
               f"127.0.0.1:{mport}"] + self.args
        nice, cpus = self.nice, self.cpus

        def prepare():  # in the child, before exec: niceness and CPU affinity
            if nice:
                os.nice(nice)
            if cpus:
                os.sched_setaffinity(0, cpus)

        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1,
                                     preexec_fn=prepare if nice or cpus else None)
        self.pid = self.proc.pid
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(timeout_s) or self.proc.poll() is not None:
            self.stop()
            sys.exit("dogserve did not start:\n" + "".join(self.output))
        return self

    def _read(self):
        for line in self.proc.stdout:
            self.output.append(line)
            if READY_MARK in line:
                self._ready.set()
        self._ready.set()

    def alive(self):
        if self.proc is not None:
            return self.proc.poll() is None
        try:
            os.kill(self.pid, 0)
            return True
        except OSError:
            return False

    def signal(self, sig):
        os.kill(self.pid, sig)

    def stop(self, timeout_s=30):
        """SIGTERM (a server we started); its exit status, None if it had to be killed."""
        if self.proc is None or self.proc.poll() is not None:
            return None if self.proc is None else self.proc.returncode
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
            return None

    def log(self):
        return "".join(self.output)


def rss_mib(pid):
    """Resident set size of `pid` in MiB (/proc/PID/status VmRSS)."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def scrape(metrics_url, timeout_s=5):
    """{sample name with labels: value} of the Prometheus text."""
    with urllib.request.urlopen(metrics_url, timeout=timeout_s) as r:
        text = r.read().decode()
    out = {}
    for line in text.splitlines():
        if line and not line.startswith("#"):
            key, _, value = line.rpartition(" ")
            try:
                out[key] = float(value)
            except ValueError:
                pass
    return out


def gauge(samples, name):
    return sum(v for k, v in samples.items() if k == name or k.startswith(name + "{"))


def make_frames(make_recording, rows, cols, frames, seed=7):
    """Serialized DogGrid payloads of a dog_make_recording recording (FLOAT32 planes)."""
    from dogclient import recording  # noqa: E402 (after setup_imports)
    with tempfile.TemporaryDirectory(prefix="dogload_") as tmp:
        path = os.path.join(tmp, "frames.dogrec")
        subprocess.run([make_recording, "--out", path, "--frames", str(frames), "--rows",
                        str(rows), "--cols", str(cols), "--seed", str(seed)], check=True,
                       capture_output=True)
        return [payload for kind, payload in recording.records(path) if kind == recording.GRID]


def requests_for(grids, dtype="float32", model=""):
    """Serialized InferenceRequests for serialized DogGrids, planes re-encoded as `dtype`."""
    from dog.v1 import grid_pb2, inference_pb2
    from dogclient import planes
    codes = {"float32": grid_pb2.PLANE_DTYPE_FLOAT32, "float16": grid_pb2.PLANE_DTYPE_FLOAT16,
             "uint8": grid_pb2.PLANE_DTYPE_UINT8}
    out = []
    for payload in grids:
        grid = grid_pb2.DogGrid.FromString(payload)
        if dtype != "float32":
            arrays = planes.grid_to_arrays(grid)
            for name in planes.CHANNELS:
                getattr(grid, name).CopyFrom(planes.plane_from_array(arrays[name], codes[dtype]))
        out.append(inference_pb2.InferenceRequest(grid=grid, model_name=model)
                   .SerializeToString())
    return out


def channel(address, token=""):
    import grpc
    options = [("grpc.max_receive_message_length", 256 << 20),
               ("grpc.max_send_message_length", 256 << 20)]
    return grpc.insecure_channel(address, options=options)


def unary_method(chan, rpc):
    """A generic unary call taking and returning bytes (no (de)serialisation in the client)."""
    return chan.unary_unary(f"/dog.v1.DogInference/{rpc}")


class Results:
    """Thread-safe list of (scheduled_s, done_s, code name, sent_s)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.items = []

    def add(self, scheduled, done, code, sent=None):
        with self.lock:
            self.items.append((scheduled, done, code, scheduled if sent is None else sent))

    def snapshot(self):
        with self.lock:
            return list(self.items)


def code_name(call_or_error):
    try:
        return call_or_error.code().name
    except Exception:  # noqa: BLE001
        return "UNKNOWN"


def closed_loop(method, payloads, concurrency, duration_s, timeout_s, metadata=None,
                backoff_s=0.05):
    """`concurrency` requests outstanding for duration_s; Results (latency from send). A refused
    request (UNAVAILABLE) is sent again after `backoff_s`, as the server's retry hint asks: an
    immediate resend loop would spend the machine on refusals and understate the capacity."""
    import grpc
    results = Results()
    stop_at = time.monotonic() + duration_s
    counter = [0]
    lock = threading.Lock()
    done_all = threading.Semaphore(0)

    def issue():
        with lock:
            i = counter[0]
            counter[0] += 1
        sent = time.monotonic()
        fut = method.future(payloads[i % len(payloads)], timeout=timeout_s, metadata=metadata)

        def finished(f, sent=sent):
            now = time.monotonic()
            code = "OK" if f.exception() is None else code_name(f.exception())
            results.add(sent, now, code)
            if now < stop_at and code == "UNAVAILABLE" and backoff_s > 0:
                timer = threading.Timer(backoff_s, issue)
                timer.daemon = True
                timer.start()
            elif now < stop_at:
                issue()
            else:
                done_all.release()
        fut.add_done_callback(finished)

    for _ in range(concurrency):
        issue()
    for _ in range(concurrency):
        done_all.acquire(timeout=duration_s + timeout_s + 30)
    del grpc
    return results


def open_loop(method, payloads, rate_hz, duration_s, timeout_s, metadata=None, on_ok=None):
    """Requests at `rate_hz` (fixed spacing) for duration_s; latency counts from the scheduled
    arrival, so a client that falls behind shows in the numbers. Returns (Results, sent, lag_s)
    where lag_s is the largest delay of a send behind its schedule. `on_ok(response bytes)` is
    called for every OK answer (on gRPC's thread)."""
    results = Results()
    interval = 1.0 / rate_hz
    start = time.monotonic()
    n = int(duration_s * rate_hz)
    pending = threading.Semaphore(0)
    worst_lag = 0.0
    for i in range(n):
        scheduled = start + i * interval
        delay = scheduled - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        sent = time.monotonic()
        worst_lag = max(worst_lag, sent - scheduled)
        fut = method.future(payloads[i % len(payloads)], timeout=timeout_s, metadata=metadata)

        def finished(f, scheduled=scheduled, sent=sent):
            code = "OK" if f.exception() is None else code_name(f.exception())
            if code == "OK" and on_ok is not None:
                on_ok(f.result())
            results.add(scheduled, time.monotonic(), code, sent)
            pending.release()
        fut.add_done_callback(finished)
    for _ in range(n):
        if not pending.acquire(timeout=timeout_s + 30):
            break
    return results, n, worst_lag


def percentile(values, q):
    if not values:
        return float("nan")
    s = sorted(values)
    k = min(len(s) - 1, max(0, int(round(q / 100.0 * (len(s) - 1)))))
    return s[k]


def latencies_ms(items, code="OK", from_send=False):
    """Latencies of the `code` answers in ms, from the scheduled arrival (or from the send)."""
    return [(done - (sent if from_send else sched)) * 1000.0
            for sched, done, c, sent in items if c == code]


def table(rows, header):
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*(str(x) for x in row)) for row in rows]
    return "\n".join(lines)
