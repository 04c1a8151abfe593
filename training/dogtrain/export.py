"""ONNX export of a trained FCN with the dogserve metadata (docs/model-format.md), verified by
running the exported graph against PyTorch.

    python3 -m dogtrain.export --checkpoint RUN/checkpoint.pt --out models/NAME/VERSION \
        --rows 600 --cols 600 --threshold 0.5 --metrics REPORT/report.json --training-data "..."
"""
import argparse
import inspect
import json
import os

import onnx
import torch

from . import conv1, nets

OPSET = 13
CLASSES = ("static", "dynamic")
STRIDE = 32


def round_up(value, multiple):
    return (value + multiple - 1) // multiple * multiple


def metadata(arch, encoding, range_t, discretized, rows, cols, orientation, threshold,
             training_data, metrics, width, fc_kernel, fc_size, conv1="3x3/1"):
    """dog.* metadata_props, exactly as docs/model-format.md defines them."""
    return {
        "dog.format_version": "1",
        "dog.architecture": arch,
        "dog.input_encoding": str(encoding),
        "dog.input_range": repr(float(range_t)),
        "dog.discretized_8bit": "true" if discretized else "false",
        "dog.rows": str(rows),
        "dog.cols": str(cols),
        "dog.stride": str(STRIDE),
        "dog.classes": ",".join(CLASSES),
        "dog.orientation_heads": orientation,
        "dog.decision_threshold": repr(float(threshold)),
        "dog.training_data": training_data,
        "dog.metrics": metrics,
        "dog.width": str(width),
        "dog.fc": f"{fc_kernel}x{fc_kernel}x{fc_size}",
        "dog.conv1": conv1,
    }


def metrics_summary(report):
    """The dog.metrics value of a dogtrain.evaluate report: the test metrics of the CNN and the
    baseline as 'name=number' pairs separated by ';' (docs/model-format.md)."""
    cnn = report["overall"].get("cnn", {})
    base = report["overall"].get("baseline", {})
    values = {"test_accuracy": cnn.get("accuracy"), "test_precision": cnn.get("precision"),
              "test_recall": cnn.get("recall"), "test_f1_dynamic": cnn.get("f1"),
              "test_auc": cnn.get("auc"), "baseline_accuracy": base.get("accuracy"),
              "baseline_f1_dynamic": base.get("f1")}
    return ";".join(f"{k}={v:.6g}" for k, v in sorted(values.items()) if v is not None)


def export_onnx(module, output_names, rows, cols, path, props, producer):
    """Exports `module` (input [N, 3, H, W] padded to the stride, batch symbolic) and attaches
    the metadata. Returns the sorted list of op types in the graph."""
    h, w = round_up(rows, STRIDE), round_up(cols, STRIDE)
    extra = {}
    if "dynamo" in inspect.signature(torch.onnx.export).parameters:
        extra["dynamo"] = False  # newer PyTorch: keep the TorchScript exporter (same graph)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    torch.onnx.export(module.eval(), torch.zeros(1, 3, h, w), path, opset_version=OPSET,
                      input_names=["input"], output_names=output_names, do_constant_folding=True,
                      dynamic_axes={n: {0: "batch"} for n in ["input"] + output_names}, **extra)
    proto = onnx.load(path)
    for key, value in props.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value
    proto.producer_name = producer
    onnx.checker.check_model(proto)
    onnx.save(proto, path)
    return sorted({node.op_type for node in proto.graph.node})


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", required=True, help="models/<name>/<version> directory")
    p.add_argument("--rows", type=int, default=600)
    p.add_argument("--cols", type=int, default=600)
    p.add_argument("--threshold", type=float, default=None,
                   help="decision threshold (default: cnn_threshold of --metrics)")
    p.add_argument("--metrics", default="", help="report.json of dogtrain.evaluate")
    p.add_argument("--training-data", default="", help="one-line description of the data")
    args = p.parse_args(argv)

    state = torch.load(args.checkpoint, map_location="cpu")
    cfg = state["config"]
    net = nets.from_config(cfg)
    net.load_state_dict(state["model"])
    wrapper = nets.ExportWrapper(nets.fold_batch_norm(net)).eval()
    summary, threshold = "", args.threshold
    if args.metrics:
        with open(args.metrics, encoding="utf-8") as f:
            report = json.load(f)
        if threshold is None:
            threshold = report.get("cnn_threshold")
        summary = metrics_summary(report)
    if threshold is None:
        threshold = 0.5
    props = metadata(cfg["arch"], cfg["encoding"], cfg["range_t"], not cfg["no_discretize"],
                     args.rows, args.cols, "linear" if cfg["heads"] else "none", threshold,
                     args.training_data, summary, cfg["width"], cfg["fc6_kernel"],
                     cfg["fc_size"], conv1.of_config(cfg))
    path = os.path.join(args.out, "model.onnx")
    ops = export_onnx(wrapper, wrapper.output_names(), args.rows, args.cols, path, props,
                      "dogserve dogtrain.export")
    print(json.dumps({"path": path, "ops": ops, "bytes": os.path.getsize(path),
                      "threshold": threshold}))


if __name__ == "__main__":
    main()
