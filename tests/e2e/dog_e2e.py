"""Helpers for the end-to-end tests: free ports, a dogserve process, bounded waits, PNG reading.

Only the Python standard library; every wait is bounded and every process started here is
stopped by the context manager that started it.
"""

import contextlib
import os
import signal
import socket
import sys
import struct
import subprocess
import tempfile
import threading
import time
import urllib.request
import zlib

SERVER_READY_MARK = "dogserve: serving gRPC on"


def free_port():
    """A TCP port that was free a moment ago (bind port 0 on loopback, read it back)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, timeout_s, what, interval_s=0.1):
    """Calls predicate() until it returns a true value (returned) or timeout_s passes (raises)."""
    deadline = time.monotonic() + timeout_s
    last_error = None
    while time.monotonic() < deadline:
        try:
            value = predicate()
            if value:
                return value
        except Exception as e:  # noqa: BLE001 - reported below if the wait times out
            last_error = e
        time.sleep(interval_s)
    raise TimeoutError(f"timed out after {timeout_s} s waiting for {what}"
                       + (f" (last error: {last_error})" if last_error else ""))


def run(cmd, timeout_s=120, check=True, env=None):
    """Runs a command, returns CompletedProcess (text). Raises with its output on failure."""
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, env=env)
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} exited {proc.returncode}\nstdout:\n{proc.stdout}\n"
                             f"stderr:\n{proc.stderr}")
    return proc


class DogServe:
    """A dogserve child process on free loopback ports; use as a context manager."""

    def __init__(self, binary, extra_args=(), ready_timeout_s=60):
        self.binary = binary
        self.port = free_port()
        self.metrics_port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.metrics_url = f"http://127.0.0.1:{self.metrics_port}/metrics"
        self.extra_args = list(extra_args)
        self.ready_timeout_s = ready_timeout_s
        self.proc = None
        self.output = []
        self._ready = threading.Event()
        self._reader = None

    def __enter__(self):
        cmd = [self.binary, "--listen", self.address,
               "--metrics-listen", f"127.0.0.1:{self.metrics_port}"] + self.extra_args
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1)
        self._reader = threading.Thread(target=self._read_output, daemon=True)
        self._reader.start()
        if not self._ready.wait(self.ready_timeout_s):
            self._kill()
            raise TimeoutError(f"dogserve did not report ready within {self.ready_timeout_s} s;"
                               f" output:\n{self.log()}")
        if self.proc.poll() is not None:
            raise AssertionError(f"dogserve exited {self.proc.returncode}:\n{self.log()}")
        return self

    def _read_output(self):
        for line in self.proc.stdout:
            self.output.append(line)
            if SERVER_READY_MARK in line:
                self._ready.set()
        self._ready.set()  # EOF: the process ended; __enter__ reports it

    def log(self):
        return "".join(self.output)

    def _kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)

    def stop(self, timeout_s=20):
        """SIGTERM, then waits; returns the exit status (kills after timeout_s, returns None)."""
        if self.proc is None or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else None
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self._kill()
            return None

    def __exit__(self, exc_type, exc, tb):
        code = self.stop()
        if self._reader:
            self._reader.join(5)
        if exc_type is None and code != 0:
            raise AssertionError(f"dogserve exited {code} after SIGTERM (expected 0):\n"
                                 f"{self.log()}")
        return False


def http_get(url, timeout_s=5):
    with urllib.request.urlopen(url, timeout=timeout_s) as response:
        return response.read().decode("utf-8")


@contextlib.contextmanager
def temp_dir(prefix):
    with tempfile.TemporaryDirectory(prefix=prefix) as d:
        yield d


def read_png_rgb(path):
    """Decodes an 8-bit RGB or grey, non-interlaced PNG. Returns (width, height, rows) where
    rows[y][x] is an (r, g, b) tuple."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, width = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or colour not in (0, 2) or interlace != 0:
                raise ValueError(f"{path}: unsupported PNG (depth {depth}, colour {colour})")
            channels = 3 if colour == 2 else 1
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        filt = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if filt == 1:
                line[i] = (line[i] + a) & 0xFF
            elif filt == 2:
                line[i] = (line[i] + b) & 0xFF
            elif filt == 3:
                line[i] = (line[i] + (a + b) // 2) & 0xFF
            elif filt == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 0xFF
        prev = line
        if channels == 3:
            rows.append([tuple(line[3 * x:3 * x + 3]) for x in range(width)])
        else:
            rows.append([(v, v, v) for v in line])
    return width, height, rows


def env_path(name):
    value = os.environ.get(name)
    if not value:
        raise KeyError(f"environment variable {name} is not set (run through CTest)")
    return value


def run_main(main):
    """Runs a test's main(): a failed check (AssertionError) or a bounded wait that ran out
    (TimeoutError) prints FAIL with its message and exits 1."""
    try:
        main()
    except (AssertionError, TimeoutError) as e:
        print(f"FAIL: {e}", file=sys.stderr)
        sys.exit(1)
