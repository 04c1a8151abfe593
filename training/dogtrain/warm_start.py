"""Warm start from an exported model: a training run continues from the weights of a shipped
`model.onnx` (dogtrain.export) when the run that produced it left no checkpoint.

The export folded every batch norm into its convolution, so the exported weights are the whole
function. They are copied into a net of the same configuration built with batch norm, whose
batch norms are then made the identity and frozen (`freeze_batch_norm`): they keep their
trainable scale and shift but never normalise with batch statistics, which would change the
function the weights were trained for. The export of the continued run folds them again.

Incremental training (thesis §5.1.4) from an export: a run of a finer net of the same family
(vgg_fcn32s -> vgg_fcn16s -> vgg_fcn8s, alex_fcn32s -> alex_fcn16s -> alex_fcn4s) takes the
coarser export's backbone, fc layers and score layers; its skip scores start at zero and its
upsamplings bilinear, as when it is trained from scratch.
"""
from typing import NamedTuple

import onnx
import torch
from google.protobuf.message import DecodeError
from onnx import numpy_helper
from torch import nn

from . import conv1, nets

# Metadata of the exported model (docs/model-format.md) that must match the run's configuration,
# as (key, run config -> the value the key must have); dog.architecture is checked apart.
_MATCHING_METADATA = (
    ("dog.width", lambda cfg: str(cfg["width"])),
    ("dog.fc", lambda cfg: f"{cfg['fc6_kernel']}x{cfg['fc6_kernel']}x{cfg['fc_size']}"),
    ("dog.orientation_heads", lambda cfg: "linear" if cfg["heads"] else "none"),
    ("dog.input_encoding", lambda cfg: str(cfg["encoding"])),
)
# dogtrain.export wraps the net in nets.ExportWrapper, whose attribute is `net`.
_PREFIX = "net."


# Each family's architectures, coarsest first: an export may start a run of its own or a later one.
_FAMILIES = (nets.VGG_ARCHS, nets.ALEX_ARCHS)


def is_incremental(model_arch, run_arch):
    """True when a `run_arch` run may start from an export of the coarser `model_arch` (same
    family, strictly coarser); False for the same architecture. Raises ValueError otherwise."""
    if model_arch == run_arch:
        return False
    for family in _FAMILIES:
        if model_arch in family and run_arch in family and \
                family.index(model_arch) < family.index(run_arch):
            return True
    raise ValueError(f"metadata dog.architecture is {model_arch!r}; this run needs {run_arch!r} "
                     f"or a coarser net of its family")


def metadata_of(model):
    """The exported ONNX model's metadata_props as a dict (docs/model-format.md)."""
    return {p.key: p.value for p in model.metadata_props}


def exported_architecture(path):
    """dog.architecture of the exported model at `path`, or None when it cannot be read."""
    try:
        model = onnx.load(path)
    except (OSError, ValueError, DecodeError):
        return None
    return metadata_of(model).get("dog.architecture")


def conv1_change(props, cfg):
    """`(exported, run)` first convolutions (`KxK/stride`) when the run changes AlexNet's conv1
    stride against the export whose metadata is `props` (its weights still fit: same kernel,
    finer sampling); None when both are the same."""
    exported, run = conv1.of_metadata(props), conv1.of_config(cfg)
    return None if exported == run else (exported, run)


class Loaded(NamedTuple):
    """What load_onnx_weights did: the number of tensors copied, and conv1_change of the run
    against the export (None: the same first convolution)."""
    copied: int
    conv1_change: tuple[str, str] | None


def require_metadata(props, cfg, checks, source, hint):
    """Raises ValueError "`source`: metadata KEY is HAVE; this run needs WANT (`hint`)" for the
    first (key, run config -> value) of `checks` that the metadata `props` contradicts."""
    for key, expected in checks:
        want = expected(cfg)
        if props.get(key) != want:
            raise ValueError(f"{source}: metadata {key} is {props.get(key)!r}; this run needs "
                             f"{want!r} ({hint})")


def check_compatible(model, cfg, path):
    """Raises ValueError naming the first metadata key of `model` that the run config `cfg`
    (train.py arguments) contradicts, with both values. Returns whether the start is incremental
    (a coarser architecture of the run's family)."""
    props = metadata_of(model)
    try:
        incremental = is_incremental(props.get("dog.architecture"), cfg["arch"])
    except ValueError as e:
        raise ValueError(f"--init-onnx {path}: {e}") from None
    require_metadata(props, cfg, _MATCHING_METADATA,
                     f"--init-onnx {path}", "train with the exported model's settings")
    change = conv1_change(props, cfg)
    if change and any(conv1.alex_stride(c) is None for c in change):
        raise ValueError(f"--init-onnx {path}: metadata dog.conv1 is {change[0]!r}; this run "
                         f"needs {change[1]!r}")
    return incremental


def freeze_batch_norm(net):
    """Puts every BatchNorm2d of `net` in eval mode: it applies its running statistics and its
    trainable affine, and does not update the statistics. Call after every `net.train()`."""
    for module in net.modules():
        if isinstance(module, nn.BatchNorm2d):
            module.eval()


def load_onnx_weights(net, path, cfg, model=None):
    """Copies the weights of the exported model at `path` into `net` (built from `cfg` with batch
    norm) and makes its batch norms the identity. `model`: the file's ModelProto when the caller
    has already read it (it is then not read again). Returns a Loaded (tensors copied, conv1
    change), from one read of the file. Raises
    ValueError when the model does not fit the configuration or a weight is missing or of
    another shape; from a coarser export (incremental) only the layers the finer net adds or
    resizes (skip scores, upsamplings) may be."""
    if not cfg.get("batch_norm", False):
        raise ValueError(f"--init-onnx {path}: needs batch norm in training (leave out "
                         "--no-batch-norm); the frozen batch norms carry the warm start")
    model = model if model is not None else onnx.load(path)
    incremental = check_compatible(model, cfg, path)
    weights = {init.name[len(_PREFIX):]: numpy_helper.to_array(init)
               for init in model.graph.initializer if init.name.startswith(_PREFIX)}
    own = net.state_dict()
    copied = 0
    resized = set()
    for name, tensor in own.items():
        if name in weights:
            value = torch.from_numpy(weights[name].copy())
            if value.shape != tensor.shape:
                if incremental and _added_by_finer_net(name):
                    resized.add(name)
                    continue
                raise ValueError(f"--init-onnx {path}: {name} has shape {tuple(value.shape)}; "
                                 f"the net needs {tuple(tensor.shape)}")
            own[name] = value
            copied += 1
    missing = [n for n, m in net.named_modules() if isinstance(m, nn.Conv2d | nn.ConvTranspose2d)
               and f"{n}.weight" not in weights
               and not (incremental and _added_by_finer_net(f"{n}.weight"))]
    if missing:
        raise ValueError(f"--init-onnx {path}: no weights for {', '.join(missing)}")
    net.load_state_dict(own)
    with torch.no_grad():
        for module in net.modules():
            if isinstance(module, nn.BatchNorm2d):
                # scale = weight / sqrt(running_var + eps) = 1 exactly, shift = 0.
                module.weight.fill_(1.0)
                module.bias.zero_()
                module.running_mean.zero_()
                module.running_var.fill_(1.0 - module.eps)
    return Loaded(copied, conv1_change(metadata_of(model), cfg))


def _added_by_finer_net(name):
    """Whether parameter `name` belongs to a layer that a finer net of the family adds or resizes
    (nets.Branch: its skip scores, the upsamplings between them and the final one)."""
    return any(f".{part}." in f".{name}" for part in ("skip_scores", "ups", "final"))
