"""The first convolution of a net as export metadata `dog.conv1` spells it (`KxK/stride`), and
AlexNet's option for it (docs/model-format.md, decisions D20): `3x3/1` for VGG, `11x11/4` for
AlexNet, `11x11/2` for an AlexNet trained with `--alex-conv1-stride 2` (a 3x3/2 max pool follows).
No torch here: the model card uses it too."""

ALEX_STRIDES = (4, 2)  # the original AlexNet, or finer (dogtrain.nets, FCN._alex)
_ALEX_PREFIX = "11x11/"


def describe(arch, alex_stride=4):
    """`KxK/stride` of the first convolution of `arch` (an AlexNet at `alex_stride`)."""
    return "3x3/1" if arch.startswith("vgg") else f"{_ALEX_PREFIX}{alex_stride}"


def of_config(cfg):
    """The first convolution of the net a training run's config (train.py arguments) describes."""
    return describe(cfg["arch"], cfg.get("alex_conv1_stride", 4))


def of_metadata(props):
    """dog.conv1 of an export's metadata; older exports lack it and hold the original layers."""
    return props.get("dog.conv1") or describe(props.get("dog.architecture", ""))


def alex_stride(description):
    """AlexNet's conv1 stride in a `KxK/stride` description, or None for another first layer."""
    if not description.startswith(_ALEX_PREFIX):
        return None
    return int(description[len(_ALEX_PREFIX):])
