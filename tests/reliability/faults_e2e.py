#!/usr/bin/env python3
"""End-to-end faults with the real binaries (docs/reliability.md, "Faults" and "Security").

  faults_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN --fixtures DIR [--only NAME]

Each check prints one line with what it measured:
  server_killed     dogserve SIGKILLed under `dogctl replay --stream` and unary replay: dogctl
                    exits 1 naming UNAVAILABLE within a bound; a server restarted on the same
                    port serves the same replay completely.
  client_killed     dogctl SIGKILLed mid-stream (frames queued on a 1-worker server), 3 times:
                    dog_stream_active, dog_inflight_requests and dog_queue_depth return to 0.
  model_repo        truncated, empty and header-damaged model files: each logged as not served
                    naming its file, counted as a failed load; the good model serves, also after
                    its own file was damaged and SIGHUP re-read the configuration.
  recording         a bit flip and a cut inside frame 6 of a recording: replay, render, dataset
                    name the record, frame and byte; frames 0..5 still render.
  atomic_outputs    `dogctl replay --out` and `dogctl label` killed mid-run (server frozen with
                    SIGSTOP) leave no complete-looking output; replay/render/dataset/label on a
                    full disk (RLIMIT_FSIZE) fail with the write error and leave nothing at all.
  secrets           tokens on the real binary: wrong/missing tokens refused, no token, source id
                    or client string in dogserve's output, /metrics, dogctl's output or files;
                    TLS-only server refuses a plaintext dogctl (when openssl is installed).
"""

import argparse
import os
import re
import resource
import shutil
import signal
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
import dog_e2e  # noqa: E402

A = None  # parsed arguments


def metrics_value(server, name, **labels):
    """Sum of the samples of `name` whose labels include `labels`; None when there is none."""
    total, seen = 0.0, False
    for line in dog_e2e.http_get(server.metrics_url).splitlines():
        m = re.match(r"([a-z_]+)(?:\{(.*)\})? (\S+)$", line)
        if not m or m.group(1) != name:
            continue
        have = dict(re.findall(r'([a-z_]+)="([^"]*)"', m.group(2) or ""))
        if all(have.get(k) == v for k, v in labels.items()):
            total += float(m.group(3))
            seen = True
    return total if seen else None


def wait_idle(server, timeout_s=15):
    def idle():
        return all(metrics_value(server, name) == 0 for name in
                   ("dog_stream_active", "dog_inflight_requests", "dog_queue_depth"))
    dog_e2e.wait_until(idle, timeout_s, "stream, in-flight and queue gauges back to 0")


def process_stopped(pid):
    """True once `pid` shows the stopped state in /proc (SIGSTOP took effect), or is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("T", "t")
    except FileNotFoundError:
        return True  # gone: nothing left running


def start_stepped(cmd, answered, count, slice_s=0.005, timeout_s=30):
    """Starts `cmd` stopped and lets it run in slices of `slice_s` until answered() >= count.

    Returns the client process, stopped (SIGSTOP) and still alive, or None when it exited on its
    own first. The client only runs while the answers are counted, so however fast the machine
    replays, it is caught in the middle: a slice of 5 ms is a few frames, not a whole replay.
    """
    client = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client.send_signal(signal.SIGSTOP)
    deadline = time.monotonic() + timeout_s
    while True:
        dog_e2e.wait_until(lambda: process_stopped(client.pid), 10, "the client to stop",
                           interval_s=0.001)
        if client.poll() is not None:
            return None
        if answered() >= count:
            return client
        if time.monotonic() > deadline:
            client.kill()
            client.wait(10)
            raise TimeoutError(f"{count} answers not reached in {timeout_s} s of slices")
        client.send_signal(signal.SIGCONT)
        time.sleep(slice_s)
        client.send_signal(signal.SIGSTOP)


def make_recording(path, frames, rows, cols, seed=3, period_ms=100):
    dog_e2e.run([A.make_recording, "--out", path, "--frames", str(frames), "--rows", str(rows),
                 "--cols", str(cols), "--seed", str(seed), "--period-ms", str(period_ms)])


def records(path):
    """[(record_index, frame_index, offset, length, type)] of a .dogrec (recording-format.md)."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"DOGREC\x00\x01", "bad magic"
    out, pos, frame = [], 8, 0
    while pos < len(data):
        length, _crc, kind = struct.unpack("<IIB", data[pos:pos + 9])
        out.append((len(out), frame, pos, length, kind))
        if kind == 2:  # kGrid
            frame += 1
        pos += 9 + length
    return out


def server_on_port(port, extra_args=()):
    s = dog_e2e.DogServe(A.dogserve, extra_args)
    s.port = port
    s.address = f"127.0.0.1:{port}"
    return s


def check_server_killed(tmp):
    rec = os.path.join(tmp, "kill.dogrec")
    make_recording(rec, 60, 96, 128)  # 6 s of frames at 100 ms
    lines = []
    for mode in ("stream", "unary"):
        server = dog_e2e.DogServe(A.dogserve).__enter__()
        try:
            lines.append(kill_server_under_replay(server, rec, mode))
        finally:
            server.stop()  # SIGTERM to a dead process is a no-op; kills a live one on failure
    return lines


def kill_server_under_replay(server, rec, mode):
    """One replay (`mode`) whose server is SIGKILLed after 5 answers; a restarted server serves
    it again. Returns the report line."""
    port = server.port
    cmd = [A.dogctl, "replay", rec, "--task", "baseline", "--server", server.address,
           "--rate", "realtime", "--deadline-ms", "2000"] + (["--stream"] if mode == "stream"
                                                             else [])
    client = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rpc = "Stream" if mode == "stream" else "Baseline"
    try:
        dog_e2e.wait_until(
            lambda: (metrics_value(server, "dog_requests_total", rpc=rpc) or 0) >= 5, 20,
            "5 frames answered")
    except TimeoutError:
        client.kill()
        client.wait(10)
        raise
    server.proc.kill()
    killed = time.monotonic()
    server.proc.wait(10)
    try:
        out, err = client.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        client.kill()
        raise AssertionError(f"dogctl replay ({mode}) hung after the server was killed")
    took = time.monotonic() - killed
    assert client.returncode == 1, (mode, client.returncode, out, err)
    assert "UNAVAILABLE" in out + err, (mode, out, err)
    done = re.search(r"frames:\s+(\d+) of 60 \((\d+) ok, (\d+) errors\)", out)
    assert done, out
    # A restarted server on the same port serves the whole replay again.
    with server_on_port(port) as again:
        proc = dog_e2e.run(cmd[:cmd.index("--rate")] + (["--stream"] if mode == "stream"
                                                        else []), timeout_s=60)
        assert "frames:   60 of 60 (60 ok, 0 errors)" in proc.stdout, proc.stdout
        assert again.port == port
    error_line = ([x for x in err.splitlines() if x.startswith("dogctl replay:")]
                  or [x for x in out.splitlines() if "UNAVAILABLE" in x])[0].strip()
    return (f"{mode}: dogctl exited 1 {took:.2f} s after the kill ({done.group(2)} ok, "
            f"{done.group(3)} failed: '{error_line[:90]}'); restarted server: 60/60 ok")


def check_client_killed(tmp):
    rec = os.path.join(tmp, "client.dogrec")
    make_recording(rec, 60, 96, 128)
    # The killed clients run in slices (start_stepped): a 240-frame replay at --rate max takes
    # 70 ms on a fast machine, less than one poll of the metrics.
    long_rec = os.path.join(tmp, "client_long.dogrec")
    make_recording(long_rec, 240, 96, 128)
    lines = []
    with dog_e2e.DogServe(A.dogserve, ["--workers", "1", "--stream-window", "8"]) as server:
        # paced: the stream is open (server state) between frames; max: frames in flight;
        # frozen: the server is stopped (SIGSTOP) while the client sends, the client is killed,
        # and the server resumes to find frames of a client that is gone.
        for variant in ("paced", "max", "frozen"):
            for _ in range(3):
                before = metrics_value(server, "dog_requests_total", rpc="Stream") or 0
                client = start_stepped(
                    [A.dogctl, "replay", long_rec, "--task", "baseline", "--stream", "--server",
                     server.address] + (["--rate", "realtime"] if variant == "paced" else []),
                    lambda: metrics_value(server, "dog_requests_total", rpc="Stream") or 0,
                    before + 3)
                if client is not None:
                    break
                # The replay ended on its own within a slice: try again (a fresh stream).
            assert client is not None, (
                f"{variant}: the replay finished before the kill in 3 attempts")
            if variant == "frozen":
                server.proc.send_signal(signal.SIGSTOP)
                client.send_signal(signal.SIGCONT)  # it sends on to a server that is stopped
                time.sleep(0.5)
                client.kill()
                client.wait(10)
                server.proc.send_signal(signal.SIGCONT)
                state = "killed while the server was stopped"
            else:
                client.send_signal(signal.SIGCONT)
                active = metrics_value(server, "dog_stream_active")
                inflight = metrics_value(server, "dog_inflight_requests")
                client.kill()
                client.wait(10)
                assert active == 1, (variant, "the stream is not open at the kill", active)
                state = f"killed with {active:.0f} stream open, {inflight:.0f} frames in flight"
            assert client.returncode == -signal.SIGKILL, (variant, client.returncode)
            start = time.monotonic()
            wait_idle(server)
            lines.append(f"{variant}: {state}; gauges back to 0 after "
                         f"{time.monotonic() - start:.2f} s")
        proc = dog_e2e.run([A.dogctl, "replay", rec, "--task", "baseline", "--stream",
                            "--server", server.address], timeout_s=120)
        assert "(60 ok, 0 errors)" in proc.stdout, proc.stdout
    return lines + ["the next replay: 60/60 ok"]


def check_model_repo(tmp):
    repo = os.path.join(tmp, "models")
    good = os.path.join(A.fixtures, "alex_fcn4s_orient", "model.onnx")
    with open(good, "rb") as f:
        model = f.read()
    damaged = {"half": model[:len(model) // 2], "empty": b"",
               "header": bytes(b ^ 0xFF for b in model[:64]) + model[64:],
               "tail": model[:-7]}
    for name, data in list(damaged.items()) + [("good", model)]:
        os.makedirs(os.path.join(repo, name, "1"))
        with open(os.path.join(repo, name, "1", "model.onnx"), "wb") as f:
            f.write(data)
    config = os.path.join(tmp, "dogserve.yaml")
    with open(config, "w") as f:
        f.write(f"backend: cpu\nmodels-dir: {repo}\nmodels:\n"
                + "".join(f"  - name: {n}\n" for n in ["good"] + list(damaged)))
    rec = os.path.join(tmp, "fixture.dogrec")
    make_recording(rec, 4, 60, 90)
    lines = []
    with dog_e2e.DogServe(A.dogserve, ["--config", config]) as server:
        log = server.log()
        for name in damaged:
            path = os.path.join(repo, name, "1", "model.onnx")
            m = re.search(rf'model "{name}" version "1" is not served: (.*)', log)
            assert m and path in m.group(1), (name, log)
            assert metrics_value(server, "dog_model_loads_total", model=name,
                                 result="failed") == 1
            bad = dog_e2e.run([A.dogctl, "replay", rec, "--task", "segment", "--model", name,
                               "--server", server.address], check=False)
            assert bad.returncode == 1 and "NOT_FOUND 4" in bad.stdout, bad.stdout
            reason = m.group(1).rsplit("model.onnx: ", 1)[-1]
            assert ("model file is empty" if name == "empty" else "not a valid ONNX") in reason, \
                reason
            lines.append(f"{name} ({len(damaged[name])} bytes): not served, '{reason[:80]}'")
        replay = [A.dogctl, "replay", rec, "--task", "orient", "--model", "good", "--server",
                  server.address]
        assert "(4 ok, 0 errors)" in dog_e2e.run(replay).stdout
        # The good model's file is damaged on disk, then SIGHUP: the reload fails, it serves on.
        with open(os.path.join(repo, "good", "1", "model.onnx"), "wb") as f:
            f.write(model[:len(model) // 3])
        server.proc.send_signal(signal.SIGHUP)
        dog_e2e.wait_until(lambda: server.log().count('model "good" version "1"') >= 1
                           and "received SIGHUP" in server.log(), 20, "the SIGHUP re-read")
        time.sleep(0.5)
        assert "(4 ok, 0 errors)" in dog_e2e.run(replay).stdout
        assert metrics_value(server, "dog_model_loaded", model="good") == 1
    lines.append("good: served before and after its file was cut to a third and SIGHUP re-read it")
    return lines


def check_recording(tmp):
    rec = os.path.join(tmp, "ten.dogrec")
    make_recording(rec, 10, 32, 32)
    target = [r for r in records(rec) if r[4] == 2][6]  # the grid record of frame 6
    index, frame, offset, length, _ = target
    assert frame == 6
    with open(rec, "rb") as f:
        data = f.read()
    flipped = os.path.join(tmp, "flipped.dogrec")
    pos = offset + 9 + length // 2
    with open(flipped, "wb") as f:
        f.write(data[:pos] + bytes([data[pos] ^ 0x10]) + data[pos + 1:])
    cut = os.path.join(tmp, "cut.dogrec")
    with open(cut, "wb") as f:
        f.write(data[:pos])
    expected = {flipped: f"record {index} (frame 6) at byte {offset}: checksum mismatch",
                cut: f"record {index} (frame 6) at byte {offset}: truncated payload "
                     f"({pos - offset - 9} of {length} bytes)"}
    lines = []
    for path, message in expected.items():
        for cmd in ([A.dogctl, "replay", path, "--task", "baseline", "--server", "127.0.0.1:1"],
                    [A.dogctl, "render", path, "--frame", "6", "--out",
                     os.path.join(tmp, "f6.png")],
                    [A.dogctl, "dataset", path, "--out", os.path.join(tmp, "ds")]):
            r = dog_e2e.run(cmd, check=False)
            assert r.returncode == 1, (cmd, r.returncode, r.stdout, r.stderr)
            assert message in r.stderr, (cmd, message, r.stderr)
        assert not os.path.exists(os.path.join(tmp, "ds", "manifest.json"))
        for k in range(6):
            png = os.path.join(tmp, f"ok{k}.png")
            dog_e2e.run([A.dogctl, "render", path, "--frame", str(k), "--out", png])
            width, height, _ = dog_e2e.read_png_rgb(png)
            assert (width, height) == (64, 64), (width, height)
        lines.append(f"{os.path.basename(path)}: replay, render, dataset exit 1 with '{message}';"
                     " frames 0..5 render")
    return lines


def limited(limit_bytes):
    """preexec_fn: a file-size limit as a full disk (writes past it fail with EFBIG)."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return apply


def files_under(path):
    found = []
    for root, _, names in os.walk(path):
        found += [os.path.relpath(os.path.join(root, n), path) for n in names]
    return sorted(found)


def check_atomic_outputs(tmp):
    rec = os.path.join(tmp, "atomic.dogrec")
    make_recording(rec, 30, 64, 64)
    many = os.path.join(tmp, "many.dogrec")  # long enough to be killed in the middle
    make_recording(many, 300, 32, 32, period_ms=20)
    lines = []
    with dog_e2e.DogServe(A.dogserve) as server:
        # Killed mid-run: the client runs in slices until a few frames are answered, then the
        # server is frozen (SIGSTOP), so the client is certainly in the middle of its work when
        # it is killed.
        for name, cmd, final in (
                ("replay --out", ["replay", many, "--task", "baseline", "--rate", "realtime",
                                  "--out", os.path.join(tmp, "r", "results.dogrec")],
                 [os.path.join("r", "results.dogrec")]),
                ("label", ["label", many, "--task", "baseline", "--out", os.path.join(tmp, "l")],
                 [os.path.join("l", "annotations", "instances_default.json"),
                  os.path.join("l", "labelstudio", "tasks.json"),
                  os.path.join("l", "cvat", "annotations.xml")])):
            os.makedirs(os.path.join(tmp, "r"), exist_ok=True)
            before = metrics_value(server, "dog_requests_total", model="nuss_baseline") or 0
            client = start_stepped(
                [A.dogctl] + cmd + ["--server", server.address, "--deadline-ms", "60000"],
                lambda: metrics_value(server, "dog_requests_total", model="nuss_baseline") or 0,
                before + 5)
            assert client is not None, f"{name} finished within a 5 ms slice"
            server.proc.send_signal(signal.SIGSTOP)
            client.send_signal(signal.SIGCONT)
            try:
                time.sleep(0.3)
                client.kill()
                client.wait(10)
            finally:
                server.proc.send_signal(signal.SIGCONT)
            present = [f for f in final if os.path.exists(os.path.join(tmp, f))]
            assert not present, f"{name} killed mid-run left complete-looking {present}"
            leftovers = [f for f in files_under(tmp) if f.endswith(".partial")]
            pngs = [f for f in files_under(os.path.join(tmp, "l")) if f.endswith(".png")] \
                if name == "label" else []
            for png in pngs:  # every image that exists under its final name is whole
                dog_e2e.read_png_rgb(os.path.join(tmp, "l", png))
            if name == "replay --out":
                # The partial file is a valid recording up to its last complete record.
                partial = os.path.join(tmp, "r", "results.dogrec.partial")
                assert os.path.exists(partial), files_under(tmp)
                ok = dog_e2e.run([A.dogctl, "render", partial, "--frame", "0", "--out",
                                  os.path.join(tmp, "p0.png")], check=False)
                assert ok.returncode == 0, ok.stderr
            lines.append(f"killed {name}: no final output; {len(leftovers)} .partial file(s) "
                         f"left{', ' + str(len(pngs)) + ' whole PNGs' if pngs else ''}")
            shutil.rmtree(os.path.join(tmp, "l"), ignore_errors=True)
            shutil.rmtree(os.path.join(tmp, "r"), ignore_errors=True)

        # A full disk: every write beyond the limit fails (EFBIG). The command must fail naming
        # the write, and leave neither the output nor a partial file.
        for name, cmd, limit in (
                ("render", ["render", rec, "--frame", "2", "--scale", "4", "--out",
                            os.path.join(tmp, "full", "frame.png")], 4096),
                ("dataset", ["dataset", rec, "--out", os.path.join(tmp, "full")], 65536),
                ("replay --out", ["replay", rec, "--task", "baseline", "--server",
                                  server.address, "--out",
                                  os.path.join(tmp, "full", "res.dogrec")], 65536),
                ("label", ["label", rec, "--task", "baseline", "--server", server.address,
                           "--out", os.path.join(tmp, "full")], 512)):
            os.makedirs(os.path.join(tmp, "full"), exist_ok=True)
            r = subprocess.run([A.dogctl] + cmd, capture_output=True, text=True, timeout=60,
                               preexec_fn=limited(limit))
            assert r.returncode == 1, (name, r.returncode, r.stdout, r.stderr)
            assert "File too large" in r.stderr, (name, r.stderr)
            left = files_under(os.path.join(tmp, "full"))
            bad = [f for f in left if not f.endswith("/")]
            assert not bad, f"{name} on a full disk left {bad}"
            lines.append(f"full disk ({limit} bytes per file), {name}: exit 1, "
                         f"'{r.stderr.strip().splitlines()[-1][:100]}', nothing left")
            shutil.rmtree(os.path.join(tmp, "full"))
    return lines


def check_secrets(tmp):
    inference, admin = "inference-e2e-4c81", "admin-e2e-b2d7"
    with open(os.path.join(tmp, "inference.tokens"), "w") as f:
        f.write(f"# tokens\n{inference}\n")
    with open(os.path.join(tmp, "admin.tokens"), "w") as f:
        f.write(f"{admin}\n")
    rec = os.path.join(tmp, "tok.dogrec")
    make_recording(rec, 3, 32, 32)
    out = os.path.join(tmp, "tok_results.dogrec")
    outputs, lines = [], []
    with dog_e2e.DogServe(A.dogserve, ["--inference-token-file",
                                       os.path.join(tmp, "inference.tokens"),
                                       "--admin-token-file", os.path.join(tmp, "admin.tokens")]) \
            as server:
        base = [A.dogctl, "replay", rec, "--task", "baseline", "--server", server.address]
        for token, code in ((None, "UNAUTHENTICATED"), ("wrong-e2e-secret", "UNAUTHENTICATED"),
                            (inference, None), (admin, None)):
            for stream in ([], ["--stream"]):
                r = dog_e2e.run(base + stream + (["--token", token] if token else []),
                                check=False)
                outputs += [r.stdout, r.stderr]
                if code:
                    assert r.returncode == 1 and code in r.stdout + r.stderr, (token, r.stdout,
                                                                                 r.stderr)
                else:
                    assert r.returncode == 0, (token, r.stdout, r.stderr)
        env = dict(os.environ, DOGCTL_TOKEN=inference)
        r = dog_e2e.run(base + ["--out", out], env=env)
        outputs += [r.stdout, r.stderr]
        server.proc.send_signal(signal.SIGHUP)
        dog_e2e.wait_until(lambda: "config reloaded" in server.log(), 20, "the SIGHUP re-read")
        metrics = dog_e2e.http_get(server.metrics_url)
    with open(out, "rb") as f:
        results = f.read()
    log = server.log()
    for secret in (inference, admin, "wrong-e2e-secret"):
        assert secret not in log, f"{secret} in dogserve's output"
        assert secret not in metrics, f"{secret} in /metrics"
        assert secret.encode() not in results, f"{secret} in the results file"
        for text in outputs:
            assert secret not in text, f"{secret} in dogctl's output: {text}"
    assert "dog_make_recording" not in metrics  # the frames' source_id
    lines.append(f"tokens: 4 refused and 4 served replays; no token in {len(log)} bytes of "
                 f"server output, {len(metrics)} bytes of /metrics, the results file or "
                 f"{len(outputs)} dogctl outputs")

    if shutil.which("openssl") is None:
        lines.append("TLS: skipped (openssl not installed)")
        return lines
    key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
    sh = (f"cd '{tmp}' && printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > s.ext && "
          f"openssl req -x509 {key} -keyout ca.key -out ca.pem -days 1 -subj /CN=ca && "
          f"openssl req {key} -keyout s.key -out s.csr -subj /CN=localhost && "
          "openssl x509 -req -in s.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out s.pem "
          "-days 1 -extfile s.ext")
    subprocess.run(sh, shell=True, check=True, capture_output=True)
    with dog_e2e.DogServe(A.dogserve, ["--tls-cert", os.path.join(tmp, "s.pem"), "--tls-key",
                                       os.path.join(tmp, "s.key")]) as server:
        base = [A.dogctl, "replay", rec, "--task", "baseline", "--server",
                f"localhost:{server.port}", "--deadline-ms", "3000"]
        start = time.monotonic()
        plain = dog_e2e.run(base, check=False, timeout_s=60)
        took = time.monotonic() - start
        assert plain.returncode == 1 and "UNAVAILABLE 3" in plain.stdout, plain.stdout
        tls = dog_e2e.run(base + ["--tls-ca", os.path.join(tmp, "ca.pem")])
        assert "(3 ok, 0 errors)" in tls.stdout, tls.stdout
    lines.append(f"TLS-only dogserve: plaintext dogctl refused (UNAVAILABLE, exit 1 after "
                 f"{took:.1f} s), dogctl --tls-ca served 3/3")
    return lines


CHECKS = {"server_killed": check_server_killed, "client_killed": check_client_killed,
          "model_repo": check_model_repo, "recording": check_recording,
          "atomic_outputs": check_atomic_outputs, "secrets": check_secrets}


def main():
    global A
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    p.add_argument("--fixtures", required=True, help="tests/fixtures/models")
    p.add_argument("--only", choices=sorted(CHECKS), action="append")
    A = p.parse_args()
    for name in A.only or CHECKS:
        start = time.monotonic()
        with dog_e2e.temp_dir(f"dog_rel_{name}_") as tmp:
            lines = CHECKS[name](tmp)
        print(f"{name} ({time.monotonic() - start:.1f} s):")
        for line in lines:
            print(f"  {line}")
    print("faults_e2e: OK")


if __name__ == "__main__":
    dog_e2e.run_main(main)
