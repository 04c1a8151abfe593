#!/usr/bin/env python3
"""End-to-end: a real Prometheus scrapes dogserve's metrics endpoint. Starts dogserve, sends
baseline traffic with dogctl replay, starts `prometheus` with a generated config (1 s scrape
interval, temp storage), waits (bounded) until its HTTP API returns dog_requests_total with at
least the frames sent, and runs `promtool check metrics` on the endpoint's text (must exit 0).

  prometheus_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN --prometheus BIN
                    --promtool BIN
"""

import argparse
import json
import os
import subprocess
import sys
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402

FRAMES = 6


def query(web, expr):
    url = f"http://127.0.0.1:{web}/api/v1/query?" + urllib.parse.urlencode({"query": expr})
    reply = json.loads(dog_e2e.http_get(url))
    if reply.get("status") != "success":
        raise AssertionError(f"query {expr}: {reply}")
    return reply["data"]["result"]


def main():
    p = argparse.ArgumentParser()
    for flag in ("dogserve", "dogctl", "make-recording", "prometheus", "promtool"):
        p.add_argument(f"--{flag}", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_prom_") as tmp:
        recording = os.path.join(tmp, "input.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", str(FRAMES), "--rows",
                     "64", "--cols", "64", "--seed", "8"])
        with dog_e2e.DogServe(a.dogserve) as server:
            dog_e2e.run([a.dogctl, "replay", recording, "--task", "baseline", "--server",
                         server.address])
            metrics_text = dog_e2e.http_get(server.metrics_url)
            assert "dog_requests_total" in metrics_text, metrics_text[:2000]
            lint = subprocess.run([a.promtool, "check", "metrics"], input=metrics_text,
                                  capture_output=True, text=True, timeout=60)
            assert lint.returncode == 0, (f"promtool check metrics exited {lint.returncode}:\n"
                                          f"{lint.stdout}{lint.stderr}")

            web = dog_e2e.free_port()
            config = os.path.join(tmp, "prometheus.yml")
            with open(config, "w") as f:
                f.write("global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
                        "scrape_configs:\n  - job_name: dogserve\n"
                        f"    static_configs:\n      - targets: ['127.0.0.1:{server.metrics_port}']\n")
            check = dog_e2e.run([a.promtool, "check", "config", config], check=False)
            assert check.returncode == 0, check.stdout + check.stderr
            log_path = os.path.join(tmp, "prometheus.log")
            with open(log_path, "w") as log:
                prom = subprocess.Popen(
                    [a.prometheus, f"--config.file={config}",
                     f"--storage.tsdb.path={os.path.join(tmp, 'data')}",
                     f"--web.listen-address=127.0.0.1:{web}"],
                    stdout=log, stderr=subprocess.STDOUT)
            try:
                def series():
                    if prom.poll() is not None:
                        raise AssertionError(f"prometheus exited {prom.returncode}")
                    result = query(web, "sum(dog_requests_total)")
                    return result if result and float(result[0]["value"][1]) >= FRAMES else None

                result = dog_e2e.wait_until(series, 60, "dog_requests_total in Prometheus",
                                            interval_s=0.5)
                total = float(result[0]["value"][1])
                raw = query(web, "dog_requests_total")
                assert raw and all(r["metric"].get("job") == "dogserve" for r in raw), raw
                up = query(web, "up{job='dogserve'}")
                assert up and up[0]["value"][1] == "1", up
                print(f"prometheus saw dog_requests_total = {total:g} over {len(raw)} series")
            except (AssertionError, TimeoutError):
                with open(log_path) as f:
                    print("prometheus log:\n" + f.read()[-4000:], file=sys.stderr)
                raise
            finally:
                prom.terminate()
                try:
                    prom.wait(20)
                except subprocess.TimeoutExpired:
                    prom.kill()
                    prom.wait(10)
    print("prometheus_e2e: OK")


if __name__ == "__main__":
    dog_e2e.run_main(main)
