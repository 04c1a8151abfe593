#!/usr/bin/env python3
"""cmake --install into a staging root (DESTDIR), then the installed tree works:
the files are where docs/operations.md says, the installed dogserve starts from there with the
installed configuration, answers grpc.health.v1 (docker/healthcheck.py, the image's health check)
and /metrics, and exits 0 on SIGTERM; the installed systemd unit passes systemd-analyze verify
against the staged root; the paths the Dockerfiles copy out of their /stage install exist.

  install_tree.py --build-dir DIR --prefix P --sysconfdir D --datadir D --docdir D --bindir D
                  [--systemd-analyze BIN]
"""

import argparse
import os
import re
import subprocess
import sys

import deploy_util as du
import dog_e2e

HEALTHCHECK = du.path("docker/healthcheck.py")


def health(address, service):
    return subprocess.run([sys.executable, HEALTHCHECK, address, service], capture_output=True,
                          text=True, timeout=20)


def main():
    p = argparse.ArgumentParser()
    for flag in ("build-dir", "prefix", "sysconfdir", "datadir", "docdir", "bindir"):
        p.add_argument(f"--{flag}", required=True)
    p.add_argument("--systemd-analyze", default="")
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_deploy_install_") as stage:
        env = dict(os.environ, DESTDIR=stage)
        dog_e2e.run(["cmake", "--install", a.build_dir], env=env, timeout_s=120)

        def staged(p):
            return os.path.join(stage, p.lstrip("/"))

        bindir, conf = staged(a.bindir), staged(os.path.join(a.sysconfdir, "dogserve"))
        expected = [os.path.join(bindir, "dogserve"), os.path.join(bindir, "dogctl"),
                    os.path.join(conf, "dogserve.yaml"),
                    staged(os.path.join(a.datadir, "dogserve", "models")),
                    staged(os.path.join(a.prefix, "lib/systemd/system/dogserve.service")),
                    staged(os.path.join(a.docdir, "operations.md")),
                    staged(os.path.join(a.docdir, "metrics.md"))]
        for f in expected:
            du.check(os.path.exists(f), f"not installed: {os.path.relpath(f, stage)}")
        du.check(os.access(expected[0], os.X_OK), "installed dogserve is not executable")
        with open(os.path.join(conf, "dogserve.yaml")) as f, \
                open(du.path("configs/dogserve.yaml")) as g:
            du.check(f.read() == g.read(), "installed config differs from configs/dogserve.yaml")

        # The unit names this prefix's paths.
        with open(expected[4]) as f:
            unit = f.read()
        exec_start = re.search(r"^ExecStart=(\S+) --config (\S+)$", unit, re.M)
        du.check(exec_start is not None, "unit has no ExecStart=... --config ...")
        du.check(exec_start.group(1) == os.path.join(a.bindir, "dogserve"), exec_start.group(0))
        du.check(exec_start.group(2) == os.path.join(a.sysconfdir, "dogserve", "dogserve.yaml"),
                 exec_start.group(0))
        du.check(f"ReadOnlyPaths={os.path.join(a.datadir, 'dogserve', 'models')}" in unit,
                 "unit does not name the installed models folder read-only")

        # The installed server runs from the staging root with the installed configuration.
        server = dog_e2e.DogServe(os.path.join(bindir, "dogserve"),
                                  ["--config", os.path.join(conf, "dogserve.yaml")])
        with server:
            for service in ("", "dog.v1.DogInference", "nuss_baseline"):
                r = health(server.address, service)
                du.check(r.returncode == 0 and "SERVING" in r.stdout,
                         f"health check {service!r}: exit {r.returncode}: {r.stdout}{r.stderr}")
            r = health(server.address, "no.such.Service")
            du.check(r.returncode == 1, f"unknown service must be unhealthy: {r.stdout}")
            du.check("dog_queue_depth" in dog_e2e.http_get(server.metrics_url), "no metrics")
            version = dog_e2e.run([os.path.join(bindir, "dogctl"), "--help"])
            du.check("replay" in version.stdout, version.stdout)
        r = health(server.address, "")
        du.check(r.returncode == 1, f"stopped server must be unhealthy: {r.stdout}")
        print("installed dogserve served health and metrics, exited 0 on SIGTERM")

        if a.systemd_analyze:
            # verify checks that ExecStart= exists on this machine: check a copy of the
            # installed unit whose paths point into the staging root.
            check_dir = os.path.join(stage, "verify")
            os.makedirs(check_dir)
            copy = os.path.join(check_dir, "dogserve.service")
            with open(copy, "w") as f:
                f.write(unit.replace(f"ExecStart={a.bindir}/", f"ExecStart={bindir}/"))
            v = subprocess.run([a.systemd_analyze, "verify", "--man=no", copy],
                               capture_output=True, text=True, timeout=60)
            print(v.stdout + v.stderr, end="")
            du.check(v.returncode == 0, f"systemd-analyze verify exited {v.returncode}")
            du.check("dogserve.service" not in v.stderr,
                     f"systemd-analyze verify complains about the unit:\n{v.stderr}")
            print("systemd-analyze verify: OK")
        else:
            print("systemd-analyze not found: unit not verified")

        # Dockerfiles copy /stage/usr/local/... out of the build stage (default prefix there).
        if a.prefix == "/usr/local":
            for dockerfile in ("docker/Dockerfile.cpu", "docker/Dockerfile.cuda"):
                with open(du.path(dockerfile)) as f:
                    for src in re.findall(r"^COPY --from=build /stage(/\S+)", f.read(), re.M):
                        if src.startswith("/usr/local"):
                            du.check(os.path.exists(staged(src)),
                                     f"{dockerfile} copies {src}, which the install lacks")
            print("Dockerfile COPY --from=build paths exist in the install tree")
    print("install_tree: OK")


if __name__ == "__main__":
    du.run_main(main)
