"""Knowledge distillation (Hinton et al. 2015): a training run learns from an exported model, the
teacher, besides the ground truth. The teacher sees the same encoded batch as the student, so
the two must agree on the input (encoding, range, 8-bit discretisation); its architecture and
width may differ (e.g. the shipped VGG-8s teaching Alex-32s, docs/training.md).

The teacher is built from its export as dogtrain.warm_start builds a warm start (batch norms
folded, frozen as the identity), held in eval mode without gradients, on the run's device.
"""
from typing import NamedTuple

import onnx
import torch
from google.protobuf.message import DecodeError

from . import warm_start

# Metadata keys of the teacher that must match the run, as (key, run config -> value).
_INPUT_METADATA = (
    ("dog.input_encoding", lambda cfg: str(cfg["encoding"])),
    ("dog.input_range", lambda cfg: repr(float(cfg["range_t"]))),
    ("dog.discretized_8bit", lambda cfg: "false" if cfg["no_discretize"] else "true"),
)


class Teacher(NamedTuple):
    """The teacher's net (eval mode, no gradients) and its architecture (dog.architecture)."""
    net: torch.nn.Module
    architecture: str


def load_teacher(path, cfg, device):
    """The exported model at `path` as a Teacher for a run configured by `cfg` (train.py
    arguments). Raises ValueError naming the file and, for a model that sees other inputs than
    the run, the metadata key with both values."""
    try:
        model = onnx.load(path)
    except (OSError, ValueError, DecodeError) as e:
        raise ValueError(f"--teacher {path}: cannot read the model ({e})") from None
    props = warm_start.metadata_of(model)
    warm_start.require_metadata(props, cfg, _INPUT_METADATA, f"--teacher {path}",
                                "teacher and student see the same input")
    from . import recalibrate  # imports dogtrain.train, which imports this module
    net, teacher_cfg = recalibrate.load_export(path, device, model)
    for p in net.parameters():
        p.requires_grad_(False)
    return Teacher(net, teacher_cfg["arch"])
