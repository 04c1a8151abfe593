#!/usr/bin/env python3
"""Prometheus config and rules through promtool (check config, check rules, test rules), plus
the rules' own conventions (every alert has severity, summary and description and is exercised
by a promtool unit test), and the Grafana dashboard's structure (unique panel ids, a query in
every data panel, the provisioned data source variable, grid positions inside 24 columns).

  prometheus_grafana.py --promtool BIN
"""

import argparse
import subprocess

import deploy_util as du


def promtool(binary, *args):
    r = subprocess.run([binary, *args], capture_output=True, text=True, timeout=60,
                       cwd=du.path("deploy/prometheus"))
    print(r.stdout + r.stderr, end="")
    du.check(r.returncode == 0, f"promtool {' '.join(args)} exited {r.returncode}")


def check_rules():
    tests = du.load_yaml("deploy/prometheus/tests/dogserve-rules.test.yml")
    tested = {t["alertname"] for case in tests["tests"] for t in case.get("alert_rule_test", [])}
    alerts = []
    for rel in du.RULE_FILES:
        for group in du.load_yaml(rel)["groups"]:
            for rule in group["rules"]:
                if "alert" not in rule:
                    du.check(rule["record"].count(":") == 2,
                             f"recording rule {rule['record']}: not level:metric:operations")
                    continue
                alerts.append(rule["alert"])
                du.check(rule.get("labels", {}).get("severity") in
                         ("page", "ticket", "warning", "info"), f"{rule['alert']}: severity")
                for key in ("summary", "description"):
                    du.check(rule.get("annotations", {}).get(key), f"{rule['alert']}: no {key}")
    untested = sorted(set(alerts) - tested)
    du.check(not untested, f"alerts without a promtool test: {untested}")
    du.check(len(alerts) >= 8, f"only {len(alerts)} alerts")
    print(f"{len(alerts)} alerts, each unit-tested: OK")


def check_dashboard():
    dash = du.load_json(du.DASHBOARD)
    du.check(dash.get("uid") and dash.get("title"), "dashboard uid/title")
    names = [v["name"] for v in dash["templating"]["list"]]
    du.check(names[0] == "datasource" and {"job", "instance", "model"} <= set(names),
             f"dashboard variables {names}")
    ids, data_panels = set(), 0
    for p in dash["panels"]:
        du.check(p["id"] not in ids, f"duplicate panel id {p['id']}")
        ids.add(p["id"])
        g = p["gridPos"]
        du.check(0 <= g["x"] and g["x"] + g["w"] <= 24 and g["h"] > 0, f"panel {p['title']}")
        if p["type"] in ("row", "text"):
            continue
        data_panels += 1
        du.check(p["datasource"]["uid"] == "${datasource}", f"panel {p['title']}: data source")
        du.check(p["targets"] and all(t["expr"].strip() for t in p["targets"]),
                 f"panel {p['title']}: no query")
        du.check(len({t["refId"] for t in p["targets"]}) == len(p["targets"]),
                 f"panel {p['title']}: duplicate refId")
    titles = " ".join(p["title"] for p in dash["panels"]).lower()
    for want in ("latency", "throughput", "errors", "queue", "in-flight", "streams",
                 "objects", "dynamic cell ratio", "batch size", "model memory",
                 "model versions served", "disagreement", "expired"):
        du.check(want in titles, f"dashboard lacks a {want!r} panel")
    print(f"dashboard: {data_panels} data panels: OK")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--promtool", required=True)
    a = p.parse_args()
    promtool(a.promtool, "check", "config", "prometheus.yml")
    promtool(a.promtool, "check", "rules", *[r.split("deploy/prometheus/")[1]
                                             for r in du.RULE_FILES])
    promtool(a.promtool, "test", "rules", "tests/dogserve-rules.test.yml")
    check_rules()
    check_dashboard()
    print("prometheus_grafana: OK")


if __name__ == "__main__":
    du.run_main(main)
