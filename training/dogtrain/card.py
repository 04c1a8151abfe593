"""Writes the model card (model.md) beside an exported model: how it was trained, on what, and
what it scored against the Nuss baseline, with the ROC and learning-curve pictures.

    python3 -m dogtrain.card --run RUN_DIR --model models/NAME/VERSION
"""
import argparse
import json
import os
import shutil

from . import conv1


def pct(x):
    return "—" if x is None else f"{100 * x:.2f} %"


def num(x, fmt="{:.4f}"):
    return "—" if x is None else fmt.format(x)


def metrics_table(overall):
    cnn, base = overall.get("cnn", {}), overall.get("baseline", {})
    rows = [("accuracy", pct), ("precision", pct), ("recall", pct), ("f1", num), ("auc", num)]
    lines = ["| metric (occupied cells) | CNN | Nuss baseline |", "|---|---|---|"]
    for key, fmt in rows:
        lines.append(f"| {key} | {fmt(cnn.get(key))} | {fmt(base.get(key))} |")
    return "\n".join(lines)


def scenario_table(per):
    lines = ["| scenario | occupied cells | dynamic cells | CNN acc | CNN F1 | baseline acc | "
             "baseline F1 |", "|---|---|---|---|---|---|---|"]
    for name, rep in per.items():
        c, b = rep.get("cnn", {}), rep.get("baseline", {})
        lines.append(f"| {name} | {rep['occupied_cells']} | {rep['dynamic_cells']} | "
                     f"{pct(c.get('accuracy'))} | {num(c.get('f1'))} | {pct(b.get('accuracy'))} | "
                     f"{num(b.get('f1'))} |")
    return "\n".join(lines)


def heading_table(headings):
    if not headings:
        return "No orientation heads."
    lines = ["| objects | CNN heads: mean / std | mean velocity: mean / std | count |",
             "|---|---|---|---|"]
    for key, label in (("all", "all"), ("faster_than_2mps", "truly faster than 2 m/s")):
        rep = headings.get(key, {})
        cnn, vel = rep.get("cnn", {}), rep.get("velocity", {})
        lines.append(f"| {label} | {num(cnn.get('mean_deg'), '{:.1f}°')} / "
                     f"{num(cnn.get('std_deg'), '{:.1f}°')} | {num(vel.get('mean_deg'), '{:.1f}°')}"
                     f" / {num(vel.get('std_deg'), '{:.1f}°')} | {vel.get('count', 0)} |")
    return "\n".join(lines)


def training_data(model_dir):
    """The exported model's `dog.training_data` description (not the machine's data path)."""
    import onnx
    from . import warm_start
    proto = onnx.load(os.path.join(model_dir, "model.onnx"), load_external_data=False)
    return warm_start.metadata_of(proto).get("dog.training_data") or "not described"


def time_budget(cfg):
    budget = cfg.get("time_budget_s", 0)
    return f", time budget {budget:g} s" if budget else ""


def rotation_section(rotation):
    if not rotation:
        return "Rotation invariance: not evaluated (`dogtrain.evaluate --rotations`)."
    accs = [r["accuracy"] for r in rotation["per_angle"]]
    return (f"Rotation invariance (every {rotation.get('frame_step', 1)}th test frame rotated in "
            f"10° steps, 36 angles): accuracy {pct(min(accs))} – {pct(max(accs))}, a range of "
            f"{rotation['accuracy_range_pp']:.2f} percentage points.\n\n![rotation](rotation.png)")


def errors_section(errors):
    """The CNN's false positives from dogtrain.error_analysis (errors.json), or "" without it."""
    if not errors or "cnn" not in errors.get("overall", {}):
        return ""
    scopes = [("all", errors["overall"])] + sorted(errors["per_scenario"].items())
    bins = errors["overall"]["cnn"]["false_positives"]["by_distance"]
    from .error_analysis import bin_label  # torch only when a card has an error analysis
    heads = [bin_label(b) for b in bins]
    lines = ["| scope | false positives | " + " | ".join(heads) + " | median speed |",
             "|---" * (len(heads) + 3) + "|"]
    near_lines = []
    for scope, methods in scopes:
        fp = methods.get("cnn", {}).get("false_positives")
        if not fp:
            continue
        lines.append(f"| {scope} | {fp['count']} | " + " | ".join(
            f"{100 * b['share']:.0f} %" for b in fp["by_distance"]) +
            f" | {num(fp['median_speed_mps'], '{:.2f} m/s')} |")
        if fp.get("by_nearest_object"):
            near_lines.append(f"| {scope} | " + ", ".join(
                f"{key} {100 * v['share']:.0f} %" for key, v in fp["by_nearest_object"].items())
                + " |")
    step = errors.get("frame_step", 1)
    text = (f"## Where the false positives are\n\n`dogtrain.error_analysis` on every {step}th "
            f"frame of the {errors.get('split', 'test')} split at the decision threshold: the "
            "false-positive cells by their distance, in cells, to the nearest ground-truth "
            "dynamic cell, and the DOG's median speed on them.\n\n" + "\n".join(lines) + "\n")
    if near_lines:
        text += (f"\nBy the ground-truth object nearest to each blob (within "
                 f"{errors.get('near_m', 3):g} m; else \"no object\"):\n\n| scope | share of the "
                 "false-positive cells |\n|---|---|\n" + "\n".join(near_lines) + "\n")
    return text + "\n![false positives](errors.png)\n"


def recipe_architecture(cfg):
    """The recipe's architecture cell: the net, its first convolution (dogtrain.conv1), width,
    fc6 and heads."""
    described = conv1.of_config(cfg)
    first = described.replace("x", "×")
    if conv1.alex_stride(described) == 2:
        first += ", then a 3×3/2 max pool"
    heads = "sin/cos (linear)" if cfg["heads"] else "none"
    return (f"{cfg['arch']}, first convolution {first}, width {cfg['width']}, fc6 "
            f"{cfg['fc6_kernel']}×{cfg['fc6_kernel']}×{cfg['fc_size']}, orientation heads: {heads}")


def distillation(cfg):
    """The loss cell's words on distillation (dogtrain.distill): the teacher (the last three
    components of its path), the weight and the temperature; nothing without a teacher."""
    path = cfg.get("teacher")
    if not path:
        return ""
    shown = "/".join(os.path.normpath(path).split(os.sep)[-3:])
    a = cfg["distill_weight"]
    return (f", times {1 - a:g}, plus {a:g} × distillation from `{shown}` (temperature "
            f"{cfg['distill_temperature']:g}, on the same cells)")


def warm_start_row(cfg):
    """The recipe row naming the exported model the run continued from (its last three path
    components, models/<name>/<version>), or nothing."""
    path = cfg.get("init_onnx")
    if not path:
        return ""
    shown = "/".join(os.path.normpath(path).split(os.sep)[-3:])
    incremental = ""
    from . import warm_start  # onnx, only for runs that started from an export
    source = warm_start.exported_architecture(path)
    if source and source != cfg.get("arch"):
        incremental = (f"; incremental from `{source}`: the skip scores and upsamplings of "
                       f"`{cfg.get('arch')}` start as from scratch")
    return (f"| warm start | the weights of `{shown}` (batch norms folded there, frozen as the "
            f"identity here{incremental}) |\n")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--run", required=True)
    p.add_argument("--model", required=True)
    p.add_argument("--trained-on", default="", help="the machine, e.g. 'NVIDIA H100, 16 cores'")
    p.add_argument("--note", default="", help="a paragraph on the model's status and limits")
    args = p.parse_args(argv)
    with open(os.path.join(args.run, "history.json"), encoding="utf-8") as f:
        hist = json.load(f)
    with open(os.path.join(args.run, "eval", "report.json"), encoding="utf-8") as f:
        report = json.load(f)
    errors = None
    errors_path = os.path.join(args.run, "errors", "errors.json")
    if os.path.exists(errors_path):
        with open(errors_path, encoding="utf-8") as f:
            errors = json.load(f)
    cfg = hist["config"]
    for name in ("learning_curve.png", os.path.join("eval", "roc.png"),
                 os.path.join("eval", "rotation.png"), os.path.join("errors", "errors.png")):
        src = os.path.join(args.run, name)
        if os.path.exists(src):
            shutil.copy(src, os.path.join(args.model, os.path.basename(name)))
    last = hist["history"][-1] if hist["history"] else {}
    overall = report["overall"]
    text = f"""# {cfg['arch']} — model card

Trained with `dogtrain` (the steps of `training/pipeline.sh`) {'from the weights of an exported model (recipe row "warm start")' if cfg.get('init_onnx') else 'from scratch'} on simulator
recordings; exported to `model.onnx` with the metadata of docs/model-format.md.
{(chr(10) + '**Status.** ' + args.note + chr(10)) if args.note else ''}
## Recipe

| parameter | value |
|---|---|
| architecture | {recipe_architecture(cfg)} |
| input | thesis combination {cfg['encoding']}, range [−{cfg['range_t']:g}, {cfg['range_t']:g}], 8-bit: {not cfg['no_discretize']} |
| loss | class-weighted multinomial, dynamic weight {cfg['weight']:g}{distillation(cfg)}; orientation MSE on dynamic cells × {cfg['orientation_weight']:g} |
| optimiser | {cfg['optimizer']}, lr {cfg['lr']:g} ({cfg['lr_policy']} policy), {cfg.get('iterations_done', cfg['iters'])} iterations (of {cfg['iters']}{time_budget(cfg)}), batch {cfg['batch']}, batch norm in training (folded into the convolutions at export): {cfg.get('batch_norm', False)} |
| augmentation | crops {cfg['crop'] or 'none'}, rotation in 10° steps: {cfg['rotate']}, zoom: {cfg['zoom'] or 'off'}, batches assembled on the device: {cfg.get('resident', False)} |
{warm_start_row(cfg)}| seed / device | {cfg['seed']} / {cfg['device']}{(' — ' + args.trained_on) if args.trained_on else ''} |
| data | {training_data(args.model)} (training splits: {cfg['splits']}) |

Last training window: loss {num(last.get('loss'))}, accuracy {pct(last.get('accuracy'))}
after {num(last.get('seconds'), '{:.0f}')} s.

## Test split ({report['split']}), occupied cells only (BetP(O) ≥ {report['occupancy_threshold']})

Decision threshold {num(report['cnn_threshold'], '{:.2f}')} (chosen on validation by F1); baseline
at Mahalanobis distance ≥ {report['baseline_mahalanobis_threshold']:g}.

{metrics_table(overall)}

Per scenario family:

{scenario_table(report['per_scenario'])}

Heading error per ground-truth object (absolute difference to the truth):

{heading_table(report.get('headings'))}

{rotation_section(report.get('rotation'))}

{errors_section(errors)}
![ROC](roc.png)

![learning curve](learning_curve.png)
"""
    with open(os.path.join(args.model, "model.md"), "w", encoding="utf-8") as f:
        f.write(text)
    print(f"wrote {os.path.join(args.model, 'model.md')}")


if __name__ == "__main__":
    main()
