#!/usr/bin/env python3
"""Renders the Kustomize overlays offline (kubectl kustomize: overlays/cpu, overlays/gpu and the
prelabel Job) and checks the result structurally: required fields; selectors of the Deployment,
Service, PodDisruptionBudget and ServiceMonitor match the pod labels; probe ports and Service
target ports are container ports; native gRPC probes name services the server reports;
terminationGracePeriodSeconds covers preStop + drain-timeout-s of the rendered config; the
config is configs/dogserve.yaml; GPU requests only in the GPU overlay; the HPA targets the
Deployment; the Indexed Job's shard script, run with a stand-in dogctl, labels every recording
exactly once with `dogctl label RECORDING --server ADDR --format coco --out DIR`.

  k8s_manifests.py --kubectl BIN
"""

import argparse
import os
import re
import stat
import subprocess

import yaml

import deploy_util as du

GRPC_PORT, METRICS_PORT = 50051, 9464


def render(kubectl, rel):
    r = subprocess.run([kubectl, "kustomize", du.path(rel)], capture_output=True, text=True,
                       timeout=60)
    du.check(r.returncode == 0, f"kubectl kustomize {rel} exited {r.returncode}:\n{r.stderr}")
    du.check("Warning" not in r.stderr, f"kubectl kustomize {rel} warns:\n{r.stderr}")
    docs = [d for d in yaml.safe_load_all(r.stdout) if d]
    for d in docs:
        for key in ("apiVersion", "kind", "metadata"):
            du.check(key in d, f"{rel}: object without {key}: {d}")
        du.check(d["metadata"].get("name"), f"{rel}: {d['kind']} without a name")
    return docs


def one(docs, kind):
    found = [d for d in docs if d["kind"] == kind]
    du.check(len(found) == 1, f"expected one {kind}, got {len(found)}")
    return found[0]


def matches(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


def check_pod_security(pod, where):
    sc = pod.get("securityContext", {})
    du.check(sc.get("runAsNonRoot") is True and sc.get("runAsUser", 0) != 0,
             f"{where}: pods must run as non-root")
    for c in pod["containers"]:
        csc = c.get("securityContext", {})
        du.check(csc.get("allowPrivilegeEscalation") is False, f"{where}: privilege escalation")
        du.check(csc.get("readOnlyRootFilesystem") is True, f"{where}: writable root fs")
        du.check("ALL" in csc.get("capabilities", {}).get("drop", []), f"{where}: capabilities")
        mounts = {m["name"] for m in c.get("volumeMounts", [])}
        volumes = {v["name"] for v in pod.get("volumes", [])}
        du.check(mounts <= volumes, f"{where}: mounts without volumes: {mounts - volumes}")


def check_server(docs, variant, tag):
    dep = one(docs, "Deployment")
    pod = dep["spec"]["template"]["spec"]
    labels = dep["spec"]["template"]["metadata"]["labels"]
    du.check(matches(dep["spec"]["selector"]["matchLabels"], labels),
             f"{variant}: Deployment selector does not match its pod labels")
    (c,) = pod["containers"]
    du.check(c["image"] == f"dogserve:{tag}", f"{variant}: image {c['image']}")
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    du.check(ports == {"grpc": GRPC_PORT, "metrics": METRICS_PORT}, f"{variant}: ports {ports}")
    check_pod_security(pod, variant)

    # Config: the rendered ConfigMap is configs/dogserve.yaml, mounted where --config points.
    cms = {d["metadata"]["name"]: d for d in docs if d["kind"] == "ConfigMap"}
    vol = next(v for v in pod["volumes"] if v["name"] == "config")
    cm = cms.get(vol["configMap"]["name"])
    du.check(cm is not None, f"{variant}: config volume names a missing ConfigMap")
    with open(du.path("configs/dogserve.yaml")) as f:
        du.check(cm["data"]["dogserve.yaml"] == f.read(),
                 f"{variant}: deploy/k8s/base/dogserve.yaml differs from configs/dogserve.yaml")
    config = yaml.safe_load(cm["data"]["dogserve.yaml"])
    mount = next(m for m in c["volumeMounts"] if m["name"] == "config")
    du.check(c["args"] == ["--config", f"{mount['mountPath']}/dogserve.yaml"],
             f"{variant}: args {c['args']}")
    du.check(config["listen"].endswith(f":{GRPC_PORT}") and
             config["metrics-listen"].endswith(f":{METRICS_PORT}"), f"{variant}: config ports")

    # Probes: native gRPC on the gRPC port; readiness on the inference service.
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        g = c.get(probe, {}).get("grpc")
        du.check(g is not None, f"{variant}: {probe} is not a gRPC probe")
        du.check(g["port"] == GRPC_PORT, f"{variant}: {probe} port {g['port']}")
        du.check(g.get("service", "") in ("", "dog.v1.DogInference"),
                 f"{variant}: {probe} service {g.get('service')!r} is not a health name")
    du.check(c["readinessProbe"]["grpc"].get("service") == "dog.v1.DogInference",
             f"{variant}: readiness must follow the inference service (NOT_SERVING on SIGTERM)")

    # Graceful termination: preStop sleep + shutdown grace + drain must fit in the grace period.
    pre = c["lifecycle"]["preStop"]["exec"]["command"]
    du.check(pre[0] == "sleep", f"{variant}: preStop {pre}")
    needed = (float(pre[1]) + float(config.get("shutdown-grace-s", 0))
              + float(config["drain-timeout-s"]))
    grace = pod["terminationGracePeriodSeconds"]
    du.check(needed < grace <= needed + 30,
             f"{variant}: terminationGracePeriodSeconds {grace} vs preStop+grace+drain {needed}")

    res = c["resources"]
    gpus = res.get("limits", {}).get("nvidia.com/gpu")
    if variant == "gpu":
        du.check(gpus is not None and int(gpus) >= 1, "gpu: no nvidia.com/gpu limit")
        du.check(res["requests"].get("nvidia.com/gpu") == gpus, "gpu: request != limit")
        du.check(pod.get("tolerations") and pod.get("nodeSelector"), "gpu: node placement")
    else:
        du.check(gpus is None, f"{variant}: requests a GPU")
    du.check("memory" in res["limits"] and "cpu" in res["requests"], f"{variant}: resources")

    svc = one(docs, "Service")
    du.check(svc["spec"].get("clusterIP") == "None", f"{variant}: Service is not headless")
    du.check(matches(svc["spec"]["selector"], labels), f"{variant}: Service selector")
    for sp in svc["spec"]["ports"]:
        du.check(sp["targetPort"] in ports and ports[sp["targetPort"]] == sp["port"],
                 f"{variant}: Service port {sp}")
    pdb = one(docs, "PodDisruptionBudget")
    du.check(matches(pdb["spec"]["selector"]["matchLabels"], labels), f"{variant}: PDB selector")
    du.check(pdb["spec"].get("maxUnavailable", 0) < dep["spec"].get("replicas", 1) or
             pdb["spec"].get("maxUnavailable") == 1, f"{variant}: PDB allows no disruption")
    hpa = one(docs, "HorizontalPodAutoscaler")
    ref = hpa["spec"]["scaleTargetRef"]
    du.check(ref["kind"] == "Deployment" and ref["name"] == dep["metadata"]["name"],
             f"{variant}: HPA target {ref}")
    du.check(1 <= hpa["spec"]["minReplicas"] <= hpa["spec"]["maxReplicas"], f"{variant}: HPA")
    du.check(any(m["type"] == "Pods" and m["pods"]["metric"]["name"] == "dog_queue_depth"
                 for m in hpa["spec"]["metrics"]), f"{variant}: HPA metric")
    sm = one(docs, "ServiceMonitor")
    du.check(matches(sm["spec"]["selector"]["matchLabels"], svc["metadata"]["labels"]),
             f"{variant}: ServiceMonitor selects no Service")
    du.check(all(e["port"] in {p["name"] for p in svc["spec"]["ports"]}
                 for e in sm["spec"]["endpoints"]), f"{variant}: ServiceMonitor port")
    # job label = app.kubernetes.io/name = "dogserve", as the alert rules expect.
    du.check(svc["metadata"]["labels"].get(sm["spec"]["jobLabel"]) == "dogserve",
             f"{variant}: ServiceMonitor job label would not be dogserve")
    print(f"overlays/{variant}: {len(docs)} objects: OK")
    return svc


def check_prelabel(docs, tmp):
    job = one(docs, "Job")
    spec = job["spec"]
    du.check(spec["completionMode"] == "Indexed", "prelabel: Job is not Indexed")
    pod = spec["template"]["spec"]
    du.check(pod["restartPolicy"] == "Never", "prelabel: restartPolicy")
    check_pod_security(pod, "prelabel")
    (c,) = pod["containers"]
    env = {e["name"]: e.get("value") for e in c["env"]}
    du.check(int(env["SHARDS"]) == spec["completions"], "prelabel: SHARDS != completions")
    du.check(spec["parallelism"] <= spec["completions"], "prelabel: parallelism")
    du.check(re.fullmatch(r"dns:///dogserve\.\$\(POD_NAMESPACE\)\.svc\.cluster\.local:50051",
                          env["DOG_SERVER"]), f"prelabel: server target {env['DOG_SERVER']}")
    cm = one(docs, "ConfigMap")
    vol = next(v for v in pod["volumes"] if v["name"] == "scripts")
    du.check(vol["configMap"]["name"] == cm["metadata"]["name"], "prelabel: script volume")
    mount = next(m for m in c["volumeMounts"] if m["name"] == "scripts")["mountPath"]
    du.check(c["command"] == ["/bin/sh", f"{mount}/label-shard.sh"], c["command"])

    # Run every shard with a stand-in dogctl that records its arguments.
    data, bindir = os.path.join(tmp, "data"), os.path.join(tmp, "bin")
    os.makedirs(bindir)
    log = os.path.join(tmp, "calls.log")
    fake = os.path.join(bindir, "dogctl")
    with open(fake, "w") as f:
        f.write(f'#!/bin/sh\nprintf "%s\\n" "$*" >> {log}\n')
    os.chmod(fake, stat.S_IRWXU)
    for name in ("label-shard.sh", "recordings.txt"):
        with open(os.path.join(tmp, name), "w") as f:
            f.write(cm["data"][name])
    recordings = [l for l in cm["data"]["recordings.txt"].splitlines() if l.strip()]
    for index in range(spec["completions"]):
        r = subprocess.run(["/bin/sh", os.path.join(tmp, "label-shard.sh")], timeout=30,
                           capture_output=True, text=True,
                           env={"PATH": f"{bindir}:/usr/bin:/bin", "JOB_COMPLETION_INDEX":
                                str(index), "SHARDS": env["SHARDS"], "DOG_SERVER": "ADDR",
                                "DATA": data, "LIST": os.path.join(tmp, "recordings.txt")})
        du.check(r.returncode == 0, f"shard {index}: {r.stdout}{r.stderr}")
    with open(log) as f:
        calls = f.read().splitlines()
    want = sorted(f"label {data}/{r} --server ADDR --format coco --out "
                  f"{data}/labels/{os.path.basename(r)[:-len('.dogrec')]}" for r in recordings)
    du.check(sorted(calls) == want, f"prelabel calls:\n{calls}\nexpected:\n{want}")
    print(f"prelabel: {spec['completions']} shards label {len(recordings)} recordings once: OK")


def config_keys():
    """Flag names the server accepts (server/config.cc's key table)."""
    with open(du.path("server/config.cc")) as f:
        return set(re.findall(r'^\s*\{"([a-z][a-z0-9.-]*)",', f.read(), re.M))


def check_secure(docs):
    """overlays/cpu-secure: TLS and token files from Secrets that the repository does not hold,
    flags the server knows, mounted paths, and probes that still reach the health service."""
    du.check(not [d for d in docs if d["kind"] == "Secret"],
             "cpu-secure: a Secret is rendered (secrets must not live in the repository)")
    dep = one(docs, "Deployment")
    pod = dep["spec"]["template"]["spec"]
    check_pod_security(pod, "cpu-secure")
    (c,) = pod["containers"]
    secrets = {v["name"]: v["secret"]["secretName"] for v in pod["volumes"] if "secret" in v}
    du.check(set(secrets.values()) == {"dogserve-tls", "dogserve-tokens"},
             f"cpu-secure: secret volumes {secrets}")
    mounts = {m["name"]: m for m in c["volumeMounts"]}
    roots = [mounts[n]["mountPath"] for n in secrets]
    du.check(all(mounts[n].get("readOnly") for n in secrets), "cpu-secure: writable secret mount")
    flags = dict(a[2:].split("=", 1) for a in c["args"][2:])
    keys = config_keys()
    du.check({"tls-cert", "tls-key", "inference-token-file", "admin-token-file"} <= set(flags),
             f"cpu-secure: flags {sorted(flags)}")
    for flag, value in flags.items():
        du.check(flag in keys, f"cpu-secure: --{flag} is not a dogserve key ({sorted(keys)})")
        du.check(any(value.startswith(r + "/") for r in roots),
                 f"cpu-secure: --{flag}={value} is not under a secret mount {roots}")
    env = {e["name"]: e["value"] for e in c.get("env", [])}
    du.check(any(env.get("DOG_HEALTH_TLS_CA", "").startswith(r + "/") for r in roots),
             f"cpu-secure: probe CA {env.get('DOG_HEALTH_TLS_CA')} not mounted")
    with open(du.path("docker/Dockerfile.cpu")) as f:
        installed = re.search(r"COPY docker/healthcheck.py (\S+)", f.read()).group(1)
    for probe, service in (("startupProbe", "dog.v1.DogInference"),
                           ("readinessProbe", "dog.v1.DogInference"), ("livenessProbe", "")):
        cmd = c[probe].get("exec", {}).get("command")
        du.check(cmd == [installed, f"127.0.0.1:{GRPC_PORT}", service],
                 f"cpu-secure: {probe} {c[probe]} (TLS needs the exec health check)")
    print(f"overlays/cpu-secure: {len(docs)} objects, secrets mounted, probes over TLS: OK")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--kubectl", required=True)
    a = p.parse_args()
    du.check(os.path.exists(a.kubectl), "kubectl not found (needed for kubectl kustomize)")
    v = subprocess.run([a.kubectl, "version", "--client"], capture_output=True, text=True,
                       timeout=30).stdout
    m = re.search(r"Kustomize Version: v(\d+)", v)
    du.check(m and int(m.group(1)) >= 4,
             f"kubectl with Kustomize v4 or newer needed (kubectl 1.21+), got:\n{v}")
    with open(du.path("deploy/k8s/base/dogserve.yaml")) as f, \
            open(du.path("configs/dogserve.yaml")) as g:
        du.check(f.read() == g.read(), "deploy/k8s/base/dogserve.yaml != configs/dogserve.yaml")
    for variant, tag in (("cpu", "cpu"), ("gpu", "cuda")):
        check_server(render(a.kubectl, f"deploy/k8s/overlays/{variant}"), variant, tag)
    check_secure(render(a.kubectl, "deploy/k8s/overlays/cpu-secure"))
    # The configuration reference of docs/operations.md lists every key the server accepts.
    with open(du.path("docs/operations.md")) as f:
        ops = f.read()
    missing = sorted(k for k in config_keys() | {"models"} if f"`{k}`" not in ops)
    du.check(not missing, f"docs/operations.md: configuration keys not documented: {missing}")
    import tempfile
    with tempfile.TemporaryDirectory(prefix="dog_deploy_k8s_") as tmp:
        check_prelabel(render(a.kubectl, "deploy/k8s/prelabel"), tmp)
    print("k8s_manifests: OK")


if __name__ == "__main__":
    du.run_main(main)
