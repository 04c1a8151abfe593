"""The thesis' fully convolutional networks (§3.1.3, §3.2.1): VGG FCN-32s/16s/8s and AlexNet
Alex-32s/16s/4s with deep-jet skip fusion, fully connected layers as convolutions, bilinearly
initialised deconvolutions, and optional sin/cos orientation heads that replicate the
deconvolution branch (Figure 3.7).

Shapes: the input is [N, 3, H, W] with H and W multiples of 32 (the engine pads grids to the
stride and crops back). Every layer is padded so that feature maps are exactly H/s x W/s at
stride s, so the skip branches align without crops. Outputs: `score` [N, 2, H, W] logits
(static, dynamic) and, with heads, `sin` and `cos` [N, 1, H, W] (linear regression outputs).
"""

import torch
from torch import nn

from . import conv1

VGG_ARCHS = ("vgg_fcn32s", "vgg_fcn16s", "vgg_fcn8s")
ALEX_ARCHS = ("alex_fcn32s", "alex_fcn16s", "alex_fcn4s")
ARCHS = VGG_ARCHS + ALEX_ARCHS
NUM_CLASSES = 2


def bilinear_kernel(channels, kernel_size):
    """Weights [C, C, k, k] of a bilinear upsampling, one filter per channel on the diagonal
    (Long et al.)."""
    factor = (kernel_size + 1) // 2
    center = factor - 1 if kernel_size % 2 == 1 else factor - 0.5
    og = torch.arange(kernel_size, dtype=torch.float32)
    filt = 1 - torch.abs(og - center) / factor
    kernel = filt[:, None] * filt[None, :]
    weight = torch.zeros(channels, channels, kernel_size, kernel_size)
    for c in range(channels):
        weight[c, c] = kernel
    return weight


class Upsample(nn.ConvTranspose2d):
    """Learnable x`factor` upsampling initialised bilinearly; out = factor * in exactly
    (ConvTranspose with kernel 2f, stride f, pads f/2)."""

    def __init__(self, channels, factor):
        super().__init__(channels, channels, kernel_size=2 * factor, stride=factor,
                         padding=factor // 2, bias=False)
        with torch.no_grad():
            self.weight.copy_(bilinear_kernel(channels, 2 * factor))


def conv_relu(cin, cout, k=3, stride=1, padding=None, batch_norm=False):
    """Conv (+ BatchNorm) + ReLU. Batch norm is a training aid only: `fold_batch_norm` merges it
    into the convolution before export, so the served graph has plain Conv + Relu."""
    conv = nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2 if padding is None else padding)
    return [conv, nn.BatchNorm2d(cout), nn.ReLU(inplace=True)] if batch_norm else \
        [conv, nn.ReLU(inplace=True)]


class Branch(nn.Module):
    """Score layers + deep-jet fusion + final upsampling for one output (classes, sin or cos).

    skips: list of (channels, stride) of the feature maps fused, coarsest (stride 32) first.
    """

    def __init__(self, fc_channels, skips, out_channels):
        super().__init__()
        self.score_fr = nn.Conv2d(fc_channels, out_channels, 1)
        self.skip_scores = nn.ModuleList(nn.Conv2d(c, out_channels, 1) for c, _ in skips)
        strides = [32] + [s for _, s in skips]
        self.ups = nn.ModuleList(Upsample(out_channels, strides[i] // strides[i + 1])
                                 for i in range(len(skips)))
        self.final = Upsample(out_channels, strides[-1])
        for m in self.skip_scores:  # skip scores start at zero as in Long et al.
            nn.init.zeros_(m.weight)
            nn.init.zeros_(m.bias)

    def forward(self, fc, skip_features):
        x = self.score_fr(fc)
        for up, score, feat in zip(self.ups, self.skip_scores, skip_features):
            x = up(x) + score(feat)
        return self.final(x)


class FCN(nn.Module):
    """Backbone stages + fc6/fc7 as convolutions + one Branch per output."""

    def __init__(self, arch, width=64, fc_size=512, fc6_kernel=3, orientation_heads=False,
                 dropout=0.5, batch_norm=False, alex_conv1_stride=4):
        super().__init__()
        if arch not in ARCHS:
            raise ValueError(f"arch: expected one of {', '.join(ARCHS)}, got {arch!r}")
        if alex_conv1_stride not in conv1.ALEX_STRIDES or \
                (arch in VGG_ARCHS and alex_conv1_stride != 4):
            raise ValueError(f"alex_conv1_stride: expected 4 or 2 (AlexNet only), got "
                             f"{alex_conv1_stride!r} for {arch}")
        self.arch = arch
        self.alex_conv1_stride = alex_conv1_stride
        self.orientation_heads = orientation_heads
        if arch in VGG_ARCHS:
            stages, skip_points = self._vgg(width, batch_norm)
            skip_count = {"vgg_fcn32s": 0, "vgg_fcn16s": 1, "vgg_fcn8s": 2}[arch]
        else:
            stages, skip_points = self._alex(width, batch_norm, alex_conv1_stride)
            skip_count = {"alex_fcn32s": 0, "alex_fcn16s": 1, "alex_fcn4s": 2}[arch]
        self.stages = nn.ModuleList(stages)
        self.skip_points = skip_points[:skip_count]  # (stage index, channels, stride)
        top = self._out_channels(stages[-1])
        self.fc = nn.Sequential(
            *conv_relu(top, fc_size, fc6_kernel, batch_norm=batch_norm), nn.Dropout2d(dropout),
            *conv_relu(fc_size, fc_size, 1, batch_norm=batch_norm), nn.Dropout2d(dropout))
        skips = [(c, s) for _, c, s in self.skip_points]
        self.seg = Branch(fc_size, skips, NUM_CLASSES)
        if orientation_heads:
            self.sin_head = Branch(fc_size, skips, 1)
            self.cos_head = Branch(fc_size, skips, 1)
        self._init_backbone()

    def _init_backbone(self):
        """He initialisation of the ReLU convolutions: trained from scratch, PyTorch's default
        initialisation shrinks the signal layer by layer."""
        for module in list(self.stages.modules()) + list(self.fc.modules()):
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, nonlinearity="relu")
                nn.init.zeros_(module.bias)

    @staticmethod
    def _out_channels(stage):
        convs = [m for m in stage if isinstance(m, nn.Conv2d)]
        return convs[-1].out_channels

    @staticmethod
    def _vgg(w, bn):
        cfg = [(2, w), (2, 2 * w), (3, 4 * w), (3, 8 * w), (3, 8 * w)]
        stages, cin = [], 3
        for n, c in cfg:
            layers = []
            for _ in range(n):
                layers += conv_relu(cin, c, batch_norm=bn)
                cin = c
            layers.append(nn.MaxPool2d(2, 2, ceil_mode=True))
            stages.append(nn.Sequential(*layers))
        # Skip points after pool4 (stride 16) and pool3 (stride 8), coarsest first.
        return stages, [(3, 8 * w, 16), (2, 4 * w, 8)]

    @staticmethod
    def _alex(w, bn, conv1_stride):
        c1, c2, c3 = int(1.5 * w), 4 * w, 6 * w  # 96, 256, 384 at w = 64
        pool = lambda: nn.MaxPool2d(3, 2, padding=1, ceil_mode=False)  # noqa: E731
        # conv1 at stride 4 (AlexNet), or at stride 2 followed by a pool back to stride 4: the
        # same weights, every cell's neighbourhood seen (a pedestrian is about 3 x 3 cells).
        first = conv_relu(3, c1, 11, stride=conv1_stride, padding=5, batch_norm=bn)
        stages = [
            nn.Sequential(*first, *([pool()] if conv1_stride == 2 else [])),  # stride 4
            nn.Sequential(pool(), *conv_relu(c1, c2, 5, batch_norm=bn), pool()),     # stride 16
            nn.Sequential(*conv_relu(c2, c3, batch_norm=bn), *conv_relu(c3, c3, batch_norm=bn),
                          *conv_relu(c3, c2, batch_norm=bn), pool()),
        ]
        # Skip points after pool2 (stride 16) and conv1 (stride 4), coarsest first.
        return stages, [(1, c2, 16), (0, c1, 4)]

    def forward(self, x):
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        fc = self.fc(x)
        skip_features = [feats[i] for i, _, _ in self.skip_points]
        outputs = {"score": self.seg(fc, skip_features)}
        if self.orientation_heads:
            outputs["sin"] = self.sin_head(fc, skip_features)
            outputs["cos"] = self.cos_head(fc, skip_features)
        return outputs

    def stride(self):
        return 32


class ExportWrapper(nn.Module):
    """The graph the engine serves (docs/model-format.md): input "input" [N, 3, H, W]; outputs
    "scores" = softmax over the classes [N, 2, H, W] and, with heads, "sin", "cos" [N, 1, H, W]."""

    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, x):
        out = self.net(x)
        scores = torch.softmax(out["score"], dim=1)
        if self.net.orientation_heads:
            return scores, out["sin"], out["cos"]
        return scores

    def output_names(self):
        return ["scores", "sin", "cos"] if self.net.orientation_heads else ["scores"]


def build(arch, **kwargs):
    return FCN(arch, **kwargs)


def from_config(cfg):
    """The network a training run's config (train.py arguments) describes."""
    return FCN(cfg["arch"], width=cfg["width"], fc_size=cfg["fc_size"],
               fc6_kernel=cfg["fc6_kernel"], orientation_heads=cfg["heads"],
               batch_norm=cfg.get("batch_norm", False),
               alex_conv1_stride=cfg.get("alex_conv1_stride", 4))


def fold_batch_norm(net):
    """A copy of `net` (in eval mode) with every Conv + BatchNorm pair merged into one Conv and
    the BatchNorm replaced by Identity: the same function in inference, plain ops for ONNX."""
    import copy
    folded = copy.deepcopy(net).eval()
    for seq in [m for m in folded.modules() if isinstance(m, nn.Sequential)]:
        children = list(seq.named_children())
        for (_, conv), (bn_name, bn) in zip(children, children[1:]):
            if isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d):
                scale = bn.weight.detach() / torch.sqrt(bn.running_var + bn.eps)
                with torch.no_grad():
                    conv.weight.mul_(scale[:, None, None, None])
                    conv.bias.copy_((conv.bias - bn.running_mean) * scale + bn.bias)
                setattr(seq, bn_name, nn.Identity())
    return folded


def count_flops(net, rows, cols):
    """Multiply-accumulate count x2 of the convolutions for one [1, 3, rows, cols] input."""
    flops = 0

    def hook(module, inputs, output):
        nonlocal flops
        if isinstance(module, (nn.Conv2d, nn.ConvTranspose2d)):
            k = module.kernel_size[0] * module.kernel_size[1]
            cin = module.in_channels // module.groups
            spatial = output.shape[2] * output.shape[3] if isinstance(module, nn.Conv2d) else \
                inputs[0].shape[2] * inputs[0].shape[3]
            flops += 2 * k * cin * module.out_channels * spatial

    handles = [m.register_forward_hook(hook) for m in net.modules()]
    with torch.no_grad():
        net.eval()(torch.zeros(1, 3, rows, cols))
    for h in handles:
        h.remove()
    return flops
