"""The thesis' comparisons (§5.1.2 inputs, §5.1.4 strides, AlexNet vs VGG, §5.1.7 weight factor,
§4.1.4 rotation augmentation) re-run on our data: every configuration trained for the same
wall-clock budget from the same seed, evaluated on the test split, and written up as one
markdown report with a ROC figure per comparison.

    python3 -m dogtrain.ablations --data SHARDS --work DIR --report-dir OUT \
        --budget-s 60 --parallel 3 --device cuda [--only base,enc1]

Each run trains with `dogtrain.train` and evaluates with `dogtrain.evaluate` in a subprocess (logs
in DIR/<run>.log), so several share one GPU; the runs start in the order given (--only sets it).
The report (OUT/training-report.md + PNGs + ablations.json) states for each comparison the
thesis' finding and the ranking measured here; the interpretation is left to the reader of the
numbers. It is rewritten after every finished run, and once more on SIGTERM/SIGINT (e.g. from
`timeout`): the running trainings are stopped and the runs that did not finish are listed as such,
so a job cut short still leaves the tables and figures of what finished.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from . import plots

BASE = {"arch": "vgg_fcn32s", "encoding": 2, "weight": 40, "rotate": True}

# name -> overrides of BASE
RUNS = {
    "base": {},
    "enc1": {"encoding": 1}, "enc3": {"encoding": 3}, "enc4": {"encoding": 4},
    "enc5": {"encoding": 5},
    "fcn16s": {"arch": "vgg_fcn16s"}, "fcn8s": {"arch": "vgg_fcn8s"},
    "alex32s": {"arch": "alex_fcn32s"},
    "w1": {"weight": 1}, "w180": {"weight": 180},
    "norot": {"rotate": False},
}

# (title, thesis finding, runs compared with a label each)
COMPARISONS = [
    ("Input combinations (§5.1.2)",
     "combination 2 (Occ_free, v_x,norm, v_y,norm) is best; normalising the velocities by their "
     "standard deviation helps most",
     [("base", "2: Occ_free, v_x,norm, v_y,norm"), ("enc1", "1: Occ_free, v_x, v_y"),
      ("enc3", "3: Occ_nonfree, v_x,norm, v_y,norm"), ("enc4", "4: Occ_free, v, Var"),
      ("enc5", "5: Occ_free, v, Mahalanobis")]),
    ("FCN-32s vs 16s vs 8s (§5.1.4)",
     "FCN-32s is best after refinement with the DOG occupancy: the finer strides add false "
     "positive clusters",
     [("base", "VGG FCN-32s"), ("fcn16s", "VGG FCN-16s"), ("fcn8s", "VGG FCN-8s")]),
    ("AlexNet vs VGG (§5.1.4)",
     "VGG is better, AlexNet several times faster and still usable",
     [("base", "VGG FCN-32s"), ("alex32s", "Alex-32s")]),
    ("Weight factor (§5.1.7)",
     "weighting the rare dynamic class matters; the best factor lies in the tens (60 in the "
     "final recipe); 1 under-detects the dynamic class",
     [("w1", "weight 1"), ("base", "weight 40"), ("w180", "weight 180")]),
    ("Rotation augmentation (§4.1.4)",
     "rotating the training frames in 10° steps makes the result nearly rotation invariant",
     [("base", "rotation augmentation on"), ("norot", "rotation augmentation off")]),
]


def run_config(name):
    cfg = dict(BASE)
    cfg.update(RUNS[name])
    return cfg


# Set by a SIGTERM/SIGINT: no further run starts, the running ones are terminated.
_stop = threading.Event()
_procs = set()
_procs_lock = threading.Lock()
UNFINISHED = "unfinished"  # train_and_evaluate's result for a run that the stop cut short


def _run_logged(cmd, log):
    """Runs cmd with its output in log; returns its exit code (None if stopped before start)."""
    with _procs_lock:
        if _stop.is_set():
            return None
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        _procs.add(proc)
    try:
        return proc.wait()
    finally:
        with _procs_lock:
            _procs.discard(proc)


def request_stop(signum=None, frame=None):
    """Stops the driver: no run starts any more, the running trainings/evaluations end."""
    _stop.set()
    with _procs_lock:
        for proc in _procs:
            if proc.poll() is None:
                proc.terminate()
    if signum is not None:
        print(f"signal {signum}: stopping; the report lists the unfinished runs", flush=True)


def train_and_evaluate(name, args):
    """Trains and evaluates one configuration in subprocesses; returns its report, None if it
    failed, or UNFINISHED if the driver was stopped before it ended."""
    if _stop.is_set():
        return UNFINISHED
    cfg = run_config(name)
    run_dir = os.path.join(args.work, name)
    log_path = os.path.join(args.work, f"{name}.log")
    width = args.alex_width if cfg["arch"].startswith("alex") else args.vgg_width
    train = [sys.executable, "-m", "dogtrain.train", "--data", args.data, "--out", run_dir,
             "--arch", cfg["arch"], "--width", str(width), "--fc-size", str(args.fc_size),
             "--encoding", str(cfg["encoding"]), "--weight", str(cfg["weight"]), "--lr",
             str(args.lr), "--iters", "1000000", "--time-budget-s", str(args.budget_s),
             "--batch", str(args.batch), "--crop", str(args.crop), "--device", args.device,
             "--workers", str(args.workers), "--seed", str(args.seed)]
    if cfg["rotate"]:
        train.append("--rotate")
    if args.amp:
        train.append("--amp")
    evaluate = [sys.executable, "-m", "dogtrain.evaluate", "--data", args.data, "--checkpoint",
                os.path.join(run_dir, "checkpoint.pt"), "--out", os.path.join(run_dir, "eval"),
                "--device", args.device]
    if name in ("base", "norot") and args.rotation_frame_step > 0:
        evaluate += ["--rotations", "--rotation-frame-step", str(args.rotation_frame_step)]
    start = time.time()
    with open(log_path, "w", encoding="utf-8") as log:
        for cmd in (train, evaluate):
            code = _run_logged(cmd, log)
            if code != 0:  # killed by the same signal as the driver? let its handler run first
                _stop.wait(2.0)
            if _stop.is_set():
                print(f"{name}: not finished (stopped)", flush=True)
                return UNFINISHED
            if code != 0:
                print(f"{name}: failed, see {log_path}", flush=True)
                return None
    with open(os.path.join(run_dir, "eval", "report.json"), encoding="utf-8") as f:
        report = json.load(f)
    with open(os.path.join(run_dir, "history.json"), encoding="utf-8") as f:
        report["config"] = json.load(f)["config"]
    cnn = report["overall"]["cnn"]
    print(f"{name}: AUC {cnn['auc']:.4f} F1 {cnn['f1']:.4f} accuracy {cnn['accuracy']:.4f} "
          f"({time.time() - start:.0f} s)", flush=True)
    return report


def pct(x):
    return f"{100 * x:.2f} %"


def comparison_section(index, title, thesis, members, reports, out_dir, pending=()):
    """reports: run -> report, None (failed) or UNFINISHED; pending: selected runs that have
    no result yet (still running, or not started)."""
    rows = [(run, label, reports.get(run)) for run, label in members]
    lines = [f"## {title}", "", f"**Thesis:** {thesis}.", ""]
    failed = [run for run, _, rep in rows if run in reports and rep is None]
    unfinished = [run for run, _, rep in rows
                  if run in pending or (run in reports and rep == UNFINISHED)]
    skipped = [run for run, _, _ in rows if run not in reports and run not in pending]
    if failed:
        lines += [f"Failed (training or evaluation; see the run logs): {', '.join(failed)}.", ""]
    if unfinished:
        lines += [f"Not finished (the driver stopped, or is still running, before these ended): "
                  f"{', '.join(unfinished)}.", ""]
    if skipped:
        lines += [f"Not run this time (`--only`): {', '.join(skipped)}.", ""]
    rows = [r for r in rows if isinstance(r[2], dict)]
    if not rows:
        return lines
    curves = []
    lines += ["| configuration | AUC | F1 | accuracy | precision | recall | iterations |",
              "|---|---|---|---|---|---|---|"]
    for run, label, rep in rows:
        c = rep["overall"]["cnn"]
        its = rep["config"].get("iterations_done", rep["config"]["iters"])
        lines.append(f"| {label} | {c['auc']:.4f} | {c['f1']:.4f} | {pct(c['accuracy'])} | "
                     f"{pct(c['precision'])} | {pct(c['recall'])} | {its} |")
        if "roc" in rep and "cnn" in rep["roc"]:
            pts = rep["roc"]["cnn"]
            curves.append((label, [p[0] for p in pts], [p[1] for p in pts], c["auc"]))
    base_rep = rows[0][2]
    b = base_rep["overall"]["baseline"]
    lines.append(f"| Nuss baseline (same test split) | {b['auc']:.4f} | {b['f1']:.4f} | "
                 f"{pct(b['accuracy'])} | {pct(b['precision'])} | {pct(b['recall'])} | — |")
    if "roc" in base_rep and "baseline" in base_rep["roc"]:
        pts = base_rep["roc"]["baseline"]
        curves.append(("Nuss baseline", [p[0] for p in pts], [p[1] for p in pts], b["auc"]))
    ranking = sorted(rows, key=lambda r: -r[2]["overall"]["cnn"]["auc"])
    lines += ["", "Measured ranking by AUC: " + " > ".join(label for _, label, _ in ranking) + "."]
    rotation = [(label, rep["rotation"]) for _, label, rep in rows if "rotation" in rep]
    if rotation:
        lines.append("")
        for label, rot in rotation:
            accs = [r["accuracy"] for r in rot["per_angle"]]
            lines.append(f"Rotation invariance, {label}: accuracy {pct(min(accs))} – "
                         f"{pct(max(accs))} over 36 angles ({rot['accuracy_range_pp']:.2f} pp).")
    picture = f"ablation_{index}.png"
    plots.roc_figure(curves, os.path.join(out_dir, picture), title=title)
    lines += ["", f"![{title}]({picture})", ""]
    return lines


def write_report(reports, args, pending=()):
    """Writes the report from the runs in reports; pending: selected runs without a result yet."""
    os.makedirs(args.report_dir, exist_ok=True)
    lines = ["# Training report: the thesis' comparisons on simulator data", "",
             f"Every configuration: `{BASE['arch']}` unless stated, encoding {BASE['encoding']}, "
             f"weight {BASE['weight']}, rotation augmentation on unless stated, trained from "
             f"scratch for {args.budget_s:g} s of wall-clock time (device {args.device}, batch "
             f"{args.batch}, {args.crop} × {args.crop} crops, Adam {args.lr:g}, step policy, "
             f"seed {args.seed}), evaluated on the test split's occupied cells at the threshold "
             f"chosen on validation. Generated by `python3 -m dogtrain.ablations`.", ""]
    for index, (title, thesis, members) in enumerate(COMPARISONS, start=1):
        lines += comparison_section(index, title, thesis, members, reports, args.report_dir,
                                    pending)
    path = os.path.join(args.report_dir, "training-report.md")
    _write_atomic(path, "\n".join(lines))
    finished = {k: {"overall": v["overall"], "config": v["config"], "rotation": v.get("rotation")}
                for k, v in reports.items() if isinstance(v, dict)}
    status = {k: ("finished" if isinstance(v, dict) else "failed" if v is None else UNFINISHED)
              for k, v in reports.items()}
    status.update({k: UNFINISHED for k in pending})
    _write_atomic(os.path.join(args.report_dir, "ablations.json"),
                  json.dumps({"runs": finished, "status": status}, indent=1))
    print(f"wrote {path} ({len(finished)} of {len(status)} runs finished)", flush=True)


def _write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", required=True, help="dataset directory (dogctl dataset)")
    p.add_argument("--work", required=True, help="run directories and logs")
    p.add_argument("--report-dir", required=True)
    p.add_argument("--only", default="", help="comma-separated subset of: " + ",".join(RUNS))
    p.add_argument("--budget-s", type=float, default=60.0, help="training seconds per run")
    p.add_argument("--parallel", type=int, default=2, help="runs at once")
    p.add_argument("--device", default="cuda")
    p.add_argument("--workers", type=int, default=4, help="data loader processes per run")
    p.add_argument("--vgg-width", type=int, default=16)
    p.add_argument("--alex-width", type=int, default=32)
    p.add_argument("--fc-size", type=int, default=256)
    p.add_argument("--lr", type=float, default=3.6e-4)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--crop", type=int, default=320)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--amp", action="store_true")
    p.add_argument("--rotation-frame-step", type=int, default=20)
    args = p.parse_args(argv)
    names = [n for n in args.only.split(",") if n] or list(RUNS)
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        p.error(f"--only: unknown run(s) {', '.join(unknown)}; expected some of {', '.join(RUNS)}")
    os.makedirs(args.work, exist_ok=True)
    _stop.clear()
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        previous = {sig: signal.signal(sig, request_stop) for sig in (signal.SIGTERM,
                                                                      signal.SIGINT)}
    results = {}
    try:
        with ThreadPoolExecutor(max_workers=args.parallel) as pool:
            futures = {pool.submit(train_and_evaluate, n, args): n for n in names}
            for future in as_completed(futures):
                name = futures[future]
                try:
                    results[name] = future.result()
                except Exception as e:  # e.g. an evaluation that wrote no report.json
                    print(f"{name}: failed ({type(e).__name__}: {e})", flush=True)
                    results[name] = None
                if not _stop.is_set():  # a partial report after every finished run
                    write_report(results, args, [n for n in names if n not in results])
    finally:
        if main_thread:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    results = {n: results.get(n, UNFINISHED) for n in names}
    write_report(results, args)
    if _stop.is_set():
        sys.exit(3)
    return results


if __name__ == "__main__":
    main()
