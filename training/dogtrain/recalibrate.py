"""Re-chooses the decision threshold of an exported model on a validation split and writes the
result as a new model version: the same graph and weights, the new threshold, and the test
metrics and card of an evaluation at that threshold.

    python3 -m dogtrain.recalibrate --model models/vgg_fcn32s/3 --data SHARDS \
        --out models/vgg_fcn32s/4 --work /tmp/recal-vgg [--rotations] [--error-frame-step 5]

The threshold is chosen as a training run chooses it (dogtrain.evaluate: the F1-best of 0.00,
0.01, ..., 1.00 on the validation split's occupied cells), here on whatever validation split
SHARDS holds, e.g. more seeds than the training run had; or it is given (--threshold, e.g. one
chosen on validation shards kept elsewhere), and SHARDS needs only the test split. The network
is rebuilt in PyTorch from model.onnx (dogtrain.warm_start) for the evaluation; the new
model.onnx is the old one with only its dog.decision_threshold, dog.metrics and
dog.training_data metadata replaced. The new card carries the source card's recipe section, so
the recipe survives when the source version is removed.
"""
import argparse
import json
import os
import shutil
from collections import Counter

import onnx
import torch

from . import card, conv1, data, error_analysis, evaluate, export, nets, train, warm_start

# The metadata a recalibration rewrites; every other key and the graph are copied as they are.
THRESHOLD_KEY = "dog.decision_threshold"
METRICS_KEY = "dog.metrics"
TRAINING_DATA_KEY = "dog.training_data"


def read_metadata(onnx_path):
    proto = onnx.load(onnx_path)
    return proto, warm_start.metadata_of(proto)


def config_from_metadata(props):
    """The dogtrain.train configuration of the net an exported model holds (its dog.* metadata),
    with batch norm, as dogtrain.warm_start needs it. Raises ValueError naming a missing or
    malformed key."""
    try:
        kernel, _, fc_size = props["dog.fc"].split("x")
        argv = ["--data", "-", "--out", "-", "--arch", props["dog.architecture"],
                "--width", props["dog.width"], "--fc-size", fc_size, "--fc6-kernel", kernel,
                "--encoding", props["dog.input_encoding"], "--range", props["dog.input_range"]]
    except (KeyError, ValueError) as e:
        raise ValueError(f"model metadata: needs dog.architecture, dog.width, dog.fc (KxKxN), "
                         f"dog.input_encoding and dog.input_range ({e!r})") from None
    stride = conv1.alex_stride(conv1.of_metadata(props))
    if stride is not None:
        argv += ["--alex-conv1-stride", str(stride)]
    if props.get("dog.orientation_heads") == "linear":
        argv.append("--heads")
    if props.get("dog.discretized_8bit") == "false":
        argv.append("--no-discretize")
    return vars(train.parse_args(argv))


def load_export(onnx_path, device="cpu", model=None):
    """(net, configuration): the exported model's network rebuilt in PyTorch from its metadata
    and weights, on `device`, in eval mode. `model`: the file's ModelProto when the caller has
    already read it (it is then not read again). Raises ValueError naming a missing metadata
    key."""
    proto = model if model is not None else onnx.load(onnx_path)
    cfg = config_from_metadata(warm_start.metadata_of(proto))
    net = nets.from_config(cfg)
    warm_start.load_onnx_weights(net, onnx_path, cfg, proto)
    return net.to(device).eval(), cfg


def write_checkpoint(onnx_path, path):
    """A dogtrain checkpoint ({"config", "model"}) of the exported model's net, for the tools
    that take one (dogtrain.evaluate, dogtrain.error_analysis). Returns the configuration."""
    net, cfg = load_export(onnx_path)
    torch.save({"config": cfg, "model": net.state_dict()}, path)
    return cfg


def seeds_per_family(shards_dir, split):
    """{scenario: number of recordings} of one split of a dogctl dataset."""
    return dict(sorted(Counter(r["scenario"] for r in data.load_manifest(shards_dir)["recordings"]
                               if r["split"] == split).items()))


def write_model(src_onnx, out_dir, threshold, metrics, training_data):
    """out_dir/model.onnx: src_onnx with the three rewritten metadata values."""
    proto, _ = read_metadata(src_onnx)
    values = {THRESHOLD_KEY: repr(float(threshold)), METRICS_KEY: metrics,
              TRAINING_DATA_KEY: training_data}
    for entry in proto.metadata_props:
        if entry.key in values:
            entry.value = values.pop(entry.key)
    for key, value in values.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.checker.check_model(proto)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "model.onnx")
    onnx.save(proto, path)
    return path


def source_recipe(src_dir):
    """The recipe section of the source model's card (from its "## Recipe" heading to the next
    section), or "" when the source has no card or the card no recipe."""
    try:
        with open(os.path.join(src_dir, "model.md"), encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError:
        return ""
    start = next((i for i, line in enumerate(lines) if line.startswith("## Recipe")), None)
    if start is None:
        return ""
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")),
               len(lines))
    return "\n".join(lines[start + 1:end]).strip()


def card_text(src_dir, out_dir, report, errors, old_threshold, val_counts, note, given=False):
    """The model card of a recalibrated model: where it comes from, its threshold, the source
    card's recipe, then the test tables of dogtrain.card. `given`: the threshold came from
    --threshold, not from `val_counts`' validation recordings."""
    src = "/".join(os.path.normpath(src_dir).split(os.sep)[-3:])
    name = os.path.basename(os.path.dirname(os.path.normpath(out_dir)))
    seeds = ", ".join(f"{k} {v}" for k, v in val_counts.items())
    how = ("given with `--threshold`." if given else
           f"""the F1-best of 0.00, 0.01, …, 1.00 on
the occupied cells of the validation split.

Validation recordings per family: {seeds}.""")
    recipe = source_recipe(src_dir)
    recipe = f"## Recipe (of `{src}`)\n\n{recipe}\n\n" if recipe else ""
    occupied = f"occupied cells only (BetP(O) ≥ {report['occupancy_threshold']})"
    return f"""# {name} — model card

`{src}` with its decision threshold {'set anew' if given else 'chosen again on a validation split'}
(`dogtrain.recalibrate`). The graph and the weights are those of `{src}` (its card gives the
training data and the learning curve{'' if recipe else ', and the recipe'}); only the metadata
`dog.decision_threshold`, `dog.metrics` and `dog.training_data` differ.
{(chr(10) + '**Status.** ' + note + chr(10)) if note else ''}
## Decision threshold

{card.num(report['cnn_threshold'], '{:.2f}')} (was {card.num(old_threshold, '{:.2f}')}): {how}

{recipe}## Test split ({report['split']}), {occupied}

Baseline at Mahalanobis distance ≥ {report['baseline_mahalanobis_threshold']:g}.

{card.metrics_table(report['overall'])}

Per scenario family:

{card.scenario_table(report['per_scenario'])}

Heading error per ground-truth object (absolute difference to the truth):

{card.heading_table(report.get('headings'))}

{card.rotation_section(report.get('rotation'))}

{card.errors_section(errors)}
![ROC](roc.png)
"""


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--model", required=True, help="models/<name>/<version> to recalibrate")
    p.add_argument("--data", required=True, help="dogctl dataset with validation and test splits")
    p.add_argument("--out", required=True, help="models/<name>/<new version>")
    p.add_argument("--work", required=True, help="scratch directory (checkpoint, evaluation)")
    p.add_argument("--val-split", default="validation")
    p.add_argument("--split", default="test")
    p.add_argument("--rotations", action="store_true", help="also evaluate 36 rotations")
    p.add_argument("--rotation-frame-step", type=int, default=5)
    p.add_argument("--error-frame-step", type=int, default=0,
                   help="dogtrain.error_analysis on every n-th test frame (0: none)")
    p.add_argument("--threshold", type=float, default=None,
                   help="use this decision threshold in (0, 1] instead of choosing one on the "
                        "validation split (which then need not exist)")
    p.add_argument("--note", default="", help="a paragraph on the model's status for the card")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = p.parse_args(argv)
    if os.path.exists(os.path.join(args.out, "model.onnx")):
        raise SystemExit(f"--out {args.out}: holds a model.onnx already (versions are not "
                         "overwritten)")
    src_onnx = os.path.join(args.model, "model.onnx")
    if not os.path.isfile(src_onnx):
        raise SystemExit(f"--model {args.model}: no model.onnx there (expected "
                         "models/<name>/<version>)")
    if args.threshold is not None and not 0.0 < args.threshold <= 1.0:
        raise SystemExit(f"--threshold {args.threshold}: expected a number in (0, 1]")
    val_counts = seeds_per_family(args.data, args.val_split)
    if not val_counts and args.threshold is None:
        raise SystemExit(f"--data {args.data}: no recordings in split {args.val_split!r} (or "
                         "give --threshold)")
    _, props = read_metadata(src_onnx)
    os.makedirs(args.work, exist_ok=True)
    checkpoint = os.path.join(args.work, "checkpoint.pt")
    write_checkpoint(src_onnx, checkpoint)
    eval_dir = os.path.join(args.work, "eval")
    eval_args = ["--data", args.data, "--checkpoint", checkpoint, "--out", eval_dir,
                 "--split", args.split, "--val-split", args.val_split, "--device", args.device]
    if args.threshold is not None:
        eval_args += ["--threshold", repr(args.threshold)]
    if args.rotations:
        eval_args += ["--rotations", "--rotation-frame-step", str(args.rotation_frame_step)]
    report = evaluate.main(eval_args)
    errors = None
    if args.error_frame_step > 0:
        errors_dir = os.path.join(args.work, "errors")
        error_analysis.main(["--data", args.data, "--checkpoint", checkpoint,
                             "--report", os.path.join(eval_dir, "report.json"),
                             "--frame-step", str(args.error_frame_step), "--out", errors_dir,
                             "--device", args.device])
        with open(os.path.join(errors_dir, "errors.json"), encoding="utf-8") as f:
            errors = json.load(f)
    per_family = sorted(set(val_counts.values()))
    described = "/".join(str(n) for n in per_family)
    how = (f"set to {args.threshold:g} (dogtrain.recalibrate --threshold)"
           if args.threshold is not None else
           f"chosen on validation recordings, {described} per family (dogtrain.recalibrate)")
    training_data = f"{props.get(TRAINING_DATA_KEY) or 'not described'}; decision threshold {how}"
    path = write_model(src_onnx, args.out, report["cnn_threshold"],
                       export.metrics_summary(report), training_data)
    for src in (os.path.join(eval_dir, "roc.png"), os.path.join(eval_dir, "rotation.png"),
                os.path.join(args.work, "errors", "errors.png")):
        if os.path.exists(src):
            shutil.copy(src, os.path.join(args.out, os.path.basename(src)))
    old = props.get(THRESHOLD_KEY)
    text = card_text(args.model, args.out, report, errors, float(old) if old else None,
                     val_counts, args.note, given=args.threshold is not None)
    with open(os.path.join(args.out, "model.md"), "w", encoding="utf-8") as f:
        f.write(text)
    print(json.dumps({"model": path, "threshold": report["cnn_threshold"], "was": old,
                      "test_f1": report["overall"]["cnn"]["f1"]}))
    return report


if __name__ == "__main__":
    main()
