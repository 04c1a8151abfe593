"""Chooses whether one of several candidate exports replaces a shipped model, by the rule the
training notes fix before any candidate is evaluated (docs/decisions.md D22, D23):

    python3 -m dogtrain.choose --incumbent models/alex_fcn32s/5/model.onnx \
        --candidate G=/tmp/w/G/models/alex_fcn32s/new/model.onnx \
        --candidate I=/tmp/w/I/models/alex_fcn4s/new/model.onnx \
        --data VAL_SHARDS --confirm VAL2_SHARDS [--margin 0.005] [--out DIR]

1. Every model's decision threshold is its F1-best on the validation split of --data (as
   dogtrain.evaluate chooses it: 0.00, 0.01, ..., 1.00 on the occupied cells).
2. The candidate with the highest F1 there is the best; it replaces the incumbent only if its F1
   is at least --margin above the incumbent's there AND, every model at its threshold from 1, at
   least --margin above the incumbent's on the validation split of --confirm (recordings the
   threshold was not chosen on).

Prints a table of every model's F1 and AUC, overall and per scenario family, on both splits,
then the verdict; writes choose.json (every number and the verdict) to --out. The networks are
rebuilt in PyTorch from their exports (dogtrain.warm_start), so checkpoints are not needed.
"""
import argparse
import json
import os

import torch

from . import data, evaluate, metrics, recalibrate


def parse_candidate(text):
    """NAME=PATH of --candidate; raises argparse.ArgumentTypeError naming the expected form."""
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=PATH/model.onnx")
    return name, path


def scores(net, cfg, shards_dir, split, device, frame_step):
    """Per scenario family, the CNN's scores and the truths over the occupied cells of a split
    (no headings: the rule reads only the segmentation)."""
    return evaluate.collect(data.open_split(shards_dir, split),
                            lambda planes: evaluate.predict(net, cfg, planes, device),
                            frame_step=frame_step, headings=False)


def split_report(per_scenario, threshold):
    """F1, precision, recall, accuracy and AUC at `threshold`, overall and per family."""
    def cnn(entry):
        return evaluate.decision_report(entry["cnn"], entry["truth"], threshold)
    return {"overall": cnn(evaluate.merge(per_scenario)),
            "per_scenario": {k: cnn(e) for k, e in sorted(per_scenario.items())}}


def measure(path, args):
    """One model on both splits: {"path", "arch", "threshold", "select", "confirm"}."""
    net, cfg = recalibrate.load_export(path, args.device)
    chosen = scores(net, cfg, args.data, args.split, args.device, args.frame_step)
    merged = evaluate.merge(chosen)
    threshold, _ = metrics.best_threshold(merged["cnn"], merged["truth"])
    confirm = scores(net, cfg, args.confirm, args.confirm_split, args.device, args.frame_step)
    return {"path": path, "arch": cfg["arch"], "threshold": threshold,
            "select": split_report(chosen, threshold), "confirm": split_report(confirm, threshold)}


def decide(results, incumbent, margin):
    """The verdict of the rule over `results` ({name: measure(...)}; `incumbent` is one name):
    {"best", "gain_select", "gain_confirm", "replace", "reason"}."""
    f1 = {name: (r["select"]["overall"]["f1"], r["confirm"]["overall"]["f1"])
          for name, r in results.items()}
    candidates = [name for name in results if name != incumbent]
    best = max(candidates, key=lambda name: f1[name][0])  # the first listed wins a tie
    gain_select = f1[best][0] - f1[incumbent][0]
    gain_confirm = f1[best][1] - f1[incumbent][1]
    # Rounded so that a gain of exactly the margin, e.g. 0.8690 - 0.8640, is not lost to the
    # binary representation of the two F1 values.
    passes_select = round(gain_select, 9) >= margin
    passes_confirm = round(gain_confirm, 9) >= margin
    if passes_select and passes_confirm:
        reason = (f"{best} replaces {incumbent}: F1 {gain_select:+.4f} on the selection split and "
                  f"{gain_confirm:+.4f} on the confirming split (margin {margin})")
    else:
        failed = " and ".join(
            f"{gain:+.4f} on the {split} split" for gain, ok, split in
            ((gain_select, passes_select, "selection"), (gain_confirm, passes_confirm,
                                                         "confirming")) if not ok)
        reason = (f"{incumbent} stays: the best candidate, {best}, is {failed} against it "
                  f"(margin {margin})")
    return {"best": best, "gain_select": gain_select, "gain_confirm": gain_confirm,
            "replace": passes_select and passes_confirm, "reason": reason}


def family_f1(report, families):
    """"0.961 / 0.774 / ..." of a split_report, in the order of `families` ("-" for one absent)."""
    per = report["per_scenario"]
    return " / ".join(f"{per[f]['f1']:.3f}" if f in per else "-" for f in families)


def table(results):
    """Markdown: one row per model; F1 (threshold) and AUC on both splits, F1 per family."""
    families = sorted(next(iter(results.values()))["select"]["per_scenario"])
    lines = ["| model | threshold | F1 selection | AUC selection | F1 confirming | AUC confirming "
             f"| F1 per family ({', '.join(families)}): selection; confirming |",
             "|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        lines.append(f"| {name} | {r['threshold']:.2f} | {r['select']['overall']['f1']:.4f} | "
                     f"{r['select']['overall']['auc']:.4f} | {r['confirm']['overall']['f1']:.4f} "
                     f"| {r['confirm']['overall']['auc']:.4f} | "
                     f"{family_f1(r['select'], families)}; {family_f1(r['confirm'], families)} |")
    return "\n".join(lines)


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--incumbent", required=True, help="the shipped model's model.onnx")
    p.add_argument("--candidate", action="append", required=True, type=parse_candidate,
                   metavar="NAME=PATH", help="a candidate's model.onnx (repeat the flag)")
    p.add_argument("--data", required=True, help="dogctl dataset: the selection split")
    p.add_argument("--split", default="validation", help="its split the thresholds are chosen on")
    p.add_argument("--confirm", required=True, help="dogctl dataset: the confirming split")
    p.add_argument("--confirm-split", default="validation")
    p.add_argument("--margin", type=float, default=0.005,
                   help="F1 a candidate must gain on each split (default 0.005)")
    p.add_argument("--frame-step", type=int, default=1, help="every n-th frame of each split")
    p.add_argument("--out", default="", help="folder for choose.json (default: none written)")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = p.parse_args(argv)
    names = ["incumbent"] + [name for name, _ in args.candidate]
    if len(set(names)) != len(names):
        p.error(f"--candidate: names must be unique and not 'incumbent' (got {names[1:]})")
    for flag, path in [("--incumbent", args.incumbent)] + [
            (f"--candidate {name}", path) for name, path in args.candidate]:
        if not os.path.isfile(path):
            p.error(f"{flag}: {path}: no such file (expected an exported model.onnx)")
    if args.margin < 0:
        p.error(f"--margin: {args.margin} is negative; expected an F1 difference >= 0")
    if args.frame_step < 1:
        p.error(f"--frame-step: {args.frame_step}; expected >= 1")
    return args


def main(argv=None):
    args = parse_args(argv)
    results = {}
    for name, path in [("incumbent", args.incumbent)] + args.candidate:
        print(f"measuring {name} ({path})", flush=True)
        results[name] = measure(path, args)
        print(f"  threshold {results[name]['threshold']:.2f}: F1 "
              f"{results[name]['select']['overall']['f1']:.4f} selection, "
              f"{results[name]['confirm']['overall']['f1']:.4f} confirming", flush=True)
    verdict = decide(results, "incumbent", args.margin)
    print(table(results))
    print(verdict["reason"])
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "choose.json"), "w", encoding="utf-8") as f:
            json.dump({"margin": args.margin, "frame_step": args.frame_step,
                       "selection": f"{args.data} ({args.split})",
                       "confirming": f"{args.confirm} ({args.confirm_split})",
                       "models": results, "verdict": verdict}, f, indent=1)
    return results, verdict


if __name__ == "__main__":
    main()
