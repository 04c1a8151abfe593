#!/usr/bin/env python3
"""The Docker files without a Docker engine: every path a Dockerfile copies from the build
context exists and is not excluded by .dockerignore; COPY --from names an earlier stage; the
build stage runs what CI tests (.ci/run runs `make test`, whose prerequisite `make build` runs
scripts/install-deps.sh and the Makefile's CMake preset) and installs from the preset's build
folder; the HEALTHCHECK runs a file the image contains; docker/compose.yaml refers to existing
files and to the ports of configs/dogserve.yaml. With --dogserve, docker/runtime-packages.sh
lists installed packages for the built binary.

  docker_files.py [--dogserve BIN]
"""

import argparse
import fnmatch
import glob
import json
import os
import re
import shlex
import subprocess

import deploy_util as du

DOCKERFILES = ["docker/Dockerfile.cpu", "docker/Dockerfile.cuda"]


def instructions(rel):
    """[(INSTRUCTION, rest)] with continuation lines joined and comments dropped."""
    out, current = [], ""
    with open(du.path(rel)) as f:
        for line in f:
            stripped = line.strip()
            if not current and (not stripped or stripped.startswith("#")):
                continue
            if current and stripped.startswith("#"):
                continue
            if stripped.endswith("\\"):
                current += stripped[:-1] + " "
                continue
            current += stripped
            word, _, rest = current.partition(" ")
            out.append((word.upper(), rest.strip()))
            current = ""
    return out


def dockerignore():
    with open(du.path(".dockerignore")) as f:
        return [l.strip() for l in f if l.strip() and not l.startswith("#")]


def ignored(rel, patterns):
    parts = rel.split("/")
    for pat in patterns:
        pat = pat.lstrip("/")
        for i in range(1, len(parts) + 1):
            if fnmatch.fnmatch("/".join(parts[:i]), pat) or \
                    (pat.startswith("**/") and fnmatch.fnmatch(parts[i - 1], pat[3:])):
                return True
    return False


def makefile_recipe(target):
    with open(du.path("Makefile")) as f:
        text = f.read()
    m = re.search(rf"^{target}:([^\n]*)\n((?:\t[^\n]*\n)*)", text, re.M)
    du.check(m is not None, f"Makefile has no target {target}")
    return m.group(1).split(), m.group(2)


def check_ci_commands(rel, runs):
    with open(du.path(".ci/run")) as f:
        ci = [l.strip() for l in f if l.strip() and not l.startswith("#")]
    du.check("make test" in ci, f".ci/run should run `make test`, it runs {ci!r}")
    test_deps, _ = makefile_recipe("test")
    build_deps, build_recipe = makefile_recipe("build")
    deps_deps, deps_recipe = makefile_recipe("deps")
    du.check("build" in test_deps, "make test no longer depends on make build")
    du.check("deps" in build_deps and "scripts/install-deps.sh" in deps_recipe,
             "make build no longer runs scripts/install-deps.sh")
    with open(du.path("Makefile")) as f:
        preset = re.search(r"^PRESET \?= (\S+)", f.read(), re.M).group(1)
    presets = du.load_json("CMakePresets.json")["configurePresets"]
    binary_dir = next(p["binaryDir"] for p in presets if p["name"] == preset)
    du.check("cmake --preset $(PRESET)" in build_recipe and "cmake --build build" in build_recipe,
             f"make build recipe changed:\n{build_recipe}")
    du.check(binary_dir == "${sourceDir}/build", f"preset {preset} builds into {binary_dir}")

    joined = " && ".join(runs)
    du.check(re.search(r"(^|&& |\s)bash scripts/install-deps\.sh", joined),
             f"{rel}: does not run scripts/install-deps.sh")
    du.check(any(re.fullmatch(r"make (build|test)", r) for r in runs),
             f"{rel}: does not run `make build` (the CI build): {runs}")
    du.check("PRESET=" not in joined and "--preset" not in joined,
             f"{rel}: overrides the CMake preset CI uses")
    du.check(re.search(r"cmake --install build\b", joined),
             f"{rel}: does not install from the preset's build folder")
    for script in re.findall(r"(docker/[\w.-]+\.sh)", joined):
        du.check(os.access(du.path(script), os.X_OK), f"{rel}: runs {script}: not executable")


def check_dockerfile(rel, patterns):
    ins = instructions(rel)
    stages, runs, copied_to = [], [], set()
    du.check(ins and ins[0][0] in ("ARG", "FROM"), f"{rel}: must start with ARG/FROM")
    for word, rest in ins:
        if word == "FROM":
            m = re.search(r"\bAS\s+(\S+)", rest, re.I)
            stages.append(m.group(1) if m else None)
        elif word == "RUN":
            runs.append(rest)
        elif word in ("COPY", "ADD"):
            args = shlex.split(rest)
            flags = [x for x in args if x.startswith("--")]
            files = [x for x in args if not x.startswith("--")]
            du.check(len(files) >= 2, f"{rel}: {word} {rest}")
            copied_to.add(files[-1])
            src_stage = next((f.split("=", 1)[1] for f in flags if f.startswith("--from=")), None)
            if src_stage is not None:
                du.check(src_stage in stages[:-1],
                         f"{rel}: COPY --from={src_stage}: no such earlier stage ({stages})")
                continue
            for src in files[:-1]:
                matches = glob.glob(du.path(src))
                du.check(matches, f"{rel}: {word} {src}: no such path in the repository")
                if src != ".":
                    du.check(not ignored(os.path.normpath(src), patterns),
                             f"{rel}: {src} is excluded by .dockerignore")
        elif word == "USER":
            du.check(not rest.startswith(("root", "0")), f"{rel}: runs as root")
        elif word == "HEALTHCHECK":
            cmd = json.loads(rest[rest.index("CMD") + 3:].strip())
            du.check(cmd[0] in copied_to, f"{rel}: HEALTHCHECK runs {cmd[0]}, not copied in")
            du.check("dog.v1.DogInference" in cmd, f"{rel}: health check service name")
    du.check(len(stages) >= 2, f"{rel}: not multi-stage")
    du.check(any(w == "USER" for w, _ in ins), f"{rel}: no USER (runs as root)")
    du.check(ins[-1][0] in ("CMD", "ENTRYPOINT"), f"{rel}: ends without CMD")
    check_ci_commands(rel, runs)
    print(f"{rel}: {len(ins)} instructions, stages {stages}: OK")


def check_compose(patterns):
    compose = du.load_yaml("docker/compose.yaml")
    base = du.path("docker")
    services = compose["services"]
    for name, svc in services.items():
        build = svc.get("build")
        if build:
            ctx = os.path.normpath(os.path.join(base, build["context"]))
            du.check(ctx == du.REPO, f"compose {name}: build context is not the repository root")
            du.check(os.path.exists(os.path.join(ctx, build["dockerfile"])),
                     f"compose {name}: no {build['dockerfile']}")
        for vol in svc.get("volumes", []):
            src = vol.split(":")[0]
            if src.startswith("."):
                du.check(os.path.exists(os.path.join(base, src)),
                         f"compose {name}: volume source {src} does not exist")
    config = du.load_yaml("configs/dogserve.yaml")
    metrics_port = config["metrics-listen"].rsplit(":", 1)[1]
    grpc_port = config["listen"].rsplit(":", 1)[1]
    ports = [p.split(":")[-1] for p in services["dogserve"]["ports"]]
    du.check(grpc_port in ports and metrics_port in ports, f"compose ports {ports}")
    prom = du.load_yaml("deploy/prometheus/prometheus.yml")
    targets = [t for job in prom["scrape_configs"] if job["job_name"] == "dogserve"
               for sc in job["static_configs"] for t in sc["targets"]]
    du.check(targets == [f"dogserve:{metrics_port}"], f"Prometheus scrapes {targets}")
    ds = du.load_yaml("deploy/grafana/provisioning/datasources/prometheus.yml")
    du.check(ds["datasources"][0]["url"] == "http://prometheus:9090", "Grafana data source URL")
    dash = du.load_yaml("deploy/grafana/provisioning/dashboards/dogserve.yml")
    mounts = [v.split(":")[1] for v in services["grafana"]["volumes"]]
    du.check(dash["providers"][0]["options"]["path"] in mounts,
             "Grafana dashboard provider path is not mounted in compose")
    du.check(services["dogserve"].get("stop_grace_period") == "15s"
             and float(config.get("shutdown-grace-s", 0)) + float(config["drain-timeout-s"]) < 15,
             "compose stop_grace_period vs shutdown grace + drain")
    print(f"docker/compose.yaml: services {sorted(services)}: OK")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", default="")
    a = p.parse_args()
    patterns = dockerignore()
    for must in (".git", "build", "build-*"):
        du.check(must in patterns, f".dockerignore lacks {must}")
    for rel in DOCKERFILES:
        check_dockerfile(rel, patterns)
    check_compose(patterns)
    if a.dogserve:
        pkgs = subprocess.run([du.path("docker/runtime-packages.sh"), a.dogserve],
                              capture_output=True, text=True, timeout=60)
        du.check(pkgs.returncode == 0, f"runtime-packages.sh: {pkgs.stderr}")
        names = pkgs.stdout.split()
        print("runtime packages:", " ".join(names))
        du.check(any(n.startswith("libgrpc++") for n in names) and "libc6" in names,
                 f"runtime-packages.sh missed libraries: {names}")
        du.check(not any(n.endswith("-dev") for n in names), f"-dev package listed: {names}")
    print("docker_files: OK")


if __name__ == "__main__":
    du.run_main(main)
