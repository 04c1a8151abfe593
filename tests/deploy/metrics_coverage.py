#!/usr/bin/env python3
"""Every metric that the Prometheus rules, the Grafana dashboard and the Kubernetes HPA /
prometheus-adapter rule query is exported by a running dogserve.

Starts the built dogserve, sends Baseline frames (unary and over a Stream) and one Segment frame
(refused while no CNN is loaded: fills dog_rejected_requests_total), scrapes /metrics and checks
each referenced name against the samples: plain names must have samples; `_bucket`, `_sum` and
`_count` must belong to a histogram family with such samples. Label names used in selectors must
occur on that metric's samples, and `stage` values must be stages the server reports. Recording
rule names (level:metric:ops) must be defined by the recording rules.

  metrics_coverage.py --dogserve BIN --dogctl BIN --make-recording BIN
"""

import argparse
import os
import re
import sys

import deploy_util as du
import dog_e2e

TARGET_LABELS = {"job", "instance", "namespace", "pod"}  # added by Prometheus / the adapter


def parse_exposition(text):
    """{sample name: [label dict]}, {family: type}."""
    samples, types = {}, {}
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(None, 3)
            types[name] = kind.strip()
        elif line and not line.startswith("#"):
            m = re.match(r"([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([^}]*)\})?\s", line)
            if not m:
                continue
            labels = dict(re.findall(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"',
                                     m.group(3) or ""))
            samples.setdefault(m.group(1), []).append(labels)
    return samples, types


def main():
    p = argparse.ArgumentParser()
    for flag in ("dogserve", "dogctl", "make-recording"):
        p.add_argument(f"--{flag}", required=True)
    a = p.parse_args()

    refs = []  # (where, expr)
    rule_exprs, recorded = du.rule_exprs()
    refs += rule_exprs + du.dashboard_exprs() + du.k8s_metric_refs()
    names = {}
    for where, expr in refs:
        for name in du.metric_names(expr):
            names.setdefault(name, where)
    du.check(len([n for n in names if n.startswith("dog_")]) >= 8,
             f"too few metric names found in rules and dashboard (parser broken?): {names}")

    with dog_e2e.temp_dir("dog_deploy_metrics_") as tmp:
        recording = os.path.join(tmp, "frames.dogrec")
        dog_e2e.run([a.make_recording, "--out", recording, "--frames", "6", "--rows", "64",
                     "--cols", "64", "--seed", "5"])
        with dog_e2e.DogServe(a.dogserve) as server:
            base = [a.dogctl, "replay", recording, "--server", server.address]
            dog_e2e.run(base + ["--task", "baseline"], timeout_s=60)
            dog_e2e.run(base + ["--task", "baseline", "--stream"], timeout_s=60)
            refused = dog_e2e.run(base + ["--task", "segment"], timeout_s=60, check=False)
            du.check(refused.returncode == 1, f"segment without a CNN should fail:\n"
                     f"{refused.stdout}{refused.stderr}")
            text = dog_e2e.http_get(server.metrics_url)
    samples, types = parse_exposition(text)

    problems = []
    for name, where in sorted(names.items()):
        if ":" in name:
            if name not in recorded:
                problems.append(f"{name} ({where}): no recording rule defines it")
            continue
        family = re.sub(r"_(bucket|sum|count)$", "", name)
        if name in samples:
            if family != name and name not in types and types.get(family) != "histogram":
                problems.append(f"{name} ({where}): {family} is not a histogram")
            continue
        problems.append(f"{name} ({where}): not exported (families: "
                        f"{', '.join(sorted(types))})")

    stages = {l.get("stage") for l in samples.get("dog_request_duration_seconds_count", [])}
    for where, expr in refs:
        for metric, matchers in du.selectors(expr):
            if ":" in metric or metric not in samples:
                continue
            present = set().union(*[set(l) for l in samples[metric]])
            for label, op, value in matchers:
                if label not in present and label not in TARGET_LABELS:
                    problems.append(f"{where}: {metric} has no label {label!r} "
                                    f"(labels: {sorted(present)})")
                if label == "stage" and op in ("=", "!=") and value not in stages:
                    problems.append(f"{where}: stage {value!r} is not reported "
                                    f"(stages: {sorted(s for s in stages if s)})")

    for name in sorted(names):
        print(f"  {'recording rule' if ':' in name else 'exported':15s} {name}")
    if problems:
        raise du.Failure("\n".join(problems))
    print(f"metrics_coverage: {len(names)} referenced names, all exported or recorded: OK")


if __name__ == "__main__":
    du.run_main(main)
