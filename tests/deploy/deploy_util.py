"""Shared helpers of the deployment tests: repository paths, YAML/JSON loading, and the metric
names that PromQL expressions in rules, dashboards and Kubernetes objects refer to."""

import json
import os
import re
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "e2e"))

RULE_FILES = ["deploy/prometheus/rules/dogserve-recording.yml",
              "deploy/prometheus/rules/dogserve-alerts.yml"]
DASHBOARD = "deploy/grafana/dashboards/dogserve.json"
SERVER_METRIC_PREFIXES = ("dog_", "exposer_")
# Series that Prometheus itself attaches to every target.
PROMETHEUS_SERIES = {"up", "scrape_duration_seconds", "scrape_samples_scraped"}


class Failure(AssertionError):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def path(rel):
    return os.path.join(REPO, rel)


def load_yaml(rel):
    with open(path(rel)) as f:
        return yaml.safe_load(f)


def load_json(rel):
    with open(path(rel)) as f:
        return json.load(f)


def rule_exprs():
    """(where, expr) for every rule of the rule files; also the recorded names."""
    exprs, recorded = [], set()
    for rel in RULE_FILES:
        for group in load_yaml(rel)["groups"]:
            for rule in group["rules"]:
                name = rule.get("record") or rule.get("alert")
                exprs.append((f"{rel}: {name}", rule["expr"]))
                if "record" in rule:
                    recorded.add(rule["record"])
    return exprs, recorded


def dashboard_exprs():
    dash = load_json(DASHBOARD)
    out = []

    def walk(panels):
        for p in panels:
            for t in p.get("targets", []):
                out.append((f"{DASHBOARD}: panel {p.get('title')!r}", t["expr"]))
            walk(p.get("panels", []))

    walk(dash["panels"])
    for var in dash.get("templating", {}).get("list", []):
        if var.get("type") == "query":
            q = var["query"]["query"] if isinstance(var["query"], dict) else var["query"]
            out.append((f"{DASHBOARD}: variable {var['name']}", q))
    return out


def k8s_metric_refs():
    """Metric names the HPA and the prometheus-adapter rule use."""
    out = []
    hpa = load_yaml("deploy/k8s/base/hpa.yaml")
    for m in hpa["spec"]["metrics"]:
        if m["type"] == "Pods":
            out.append(("deploy/k8s/base/hpa.yaml", m["pods"]["metric"]["name"]))
    adapter = load_yaml("deploy/k8s/prometheus-adapter-rules.yaml")
    for rule in adapter["rules"]["custom"]:
        out.append(("deploy/k8s/prometheus-adapter-rules.yaml", rule["seriesQuery"]))
    return out


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"|\'(?:[^\'\\]|\\.)*\'')
_IDENT = re.compile(r"[a-zA-Z_:][a-zA-Z0-9_:]*")
_SELECTOR = re.compile(r"([a-zA-Z_:][a-zA-Z0-9_:]*)\s*\{([^}]*)\}")
_MATCHER = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)\s*(=~|!~|!=|=)\s*"((?:[^"\\]|\\.)*)"')


def metric_names(expr):
    """Identifiers in a PromQL expression that name server metrics or recording rules."""
    bare = _STRING.sub('""', expr)
    bare = re.sub(r"\{[^}]*\}", "{}", bare)  # label names inside selectors are not metrics
    bare = re.sub(r"\b(by|without|on|ignoring|group_left|group_right)\s*\([^)]*\)", "", bare)
    names = set()
    for m in _IDENT.finditer(bare):
        word = m.group(0)
        if word.startswith(SERVER_METRIC_PREFIXES) or word.startswith("dog:"):
            names.add(word)
    return names


def selectors(expr):
    """(metric, [(label, op, value)]) for every metric{...} selector in an expression."""
    out = []
    for m in _SELECTOR.finditer(expr):
        out.append((m.group(1), [(l, op, v) for l, op, v in _MATCHER.findall(m.group(2))]))
    return out


def run_main(main):
    try:
        main()
    except (Failure, AssertionError, TimeoutError) as e:
        print(f"FAIL: {e}", file=sys.stderr)
        sys.exit(1)
