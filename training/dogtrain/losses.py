"""Losses of the thesis: class-weighted multinomial logistic loss (§3.1.6, eq. 3.7) and the
biternion regression of the orientation heads on ground-truth dynamic cells only (§3.2.1); and,
beyond the thesis, the distillation loss against a teacher's scores (dogtrain.distill)."""
import torch
import torch.nn.functional as F


def weighted_segmentation_loss(logits, target, dynamic_weight=40.0, ignore_index=255):
    """logits [N, 2, H, W] (static, dynamic), target [N, H, W] in {0 static, 1 dynamic} or
    ignore_index. The dynamic class is weighted by `dynamic_weight`, static by 1; the loss is
    normalised by the summed weights so its scale does not depend on image size."""
    weight = torch.tensor([1.0, float(dynamic_weight)], device=logits.device, dtype=logits.dtype)
    target = target.long()
    valid = target != ignore_index
    per_cell = F.cross_entropy(logits, target, weight=weight, ignore_index=ignore_index,
                               reduction="none")
    # sum(w_i l_i) / sum(w_i), as the "mean" reduction, but 0 (not NaN) when nothing is valid
    # (e.g. a crop without occupied cells) and without reading the mask back to the host.
    total_weight = (weight[torch.where(valid, target, 0)] * valid).sum()
    return per_cell.sum() / total_weight.clamp(min=torch.finfo(logits.dtype).tiny)


def distillation_loss(student_logits, teacher_logits, valid, temperature=2.0):
    """Mean over the `valid` cells ([N, H, W] bool) of KL(teacher || student) between the class
    distributions softened by `temperature`, times temperature² (so its gradient keeps the
    scale of the hard loss's when the temperature changes; Hinton et al. 2015). Logits are
    [N, 2, H, W]; no gradient flows into the teacher's. 0 (with gradient) when no cell is valid."""
    t = float(temperature)
    log_student = F.log_softmax(student_logits / t, dim=1)
    log_teacher = F.log_softmax(teacher_logits.detach() / t, dim=1)
    per_cell = (log_teacher.exp() * (log_teacher - log_student)).sum(1)
    mask = valid.to(per_cell.dtype)
    return (per_cell * mask).sum() / mask.sum().clamp(min=1.0) * (t * t)


def orientation_loss(sin_pred, cos_pred, heading, dynamic_mask):
    """Mean squared error of (sin, cos) against the ground-truth heading, over dynamic cells.
    Returns 0 (with gradient) when a batch has no dynamic cell."""
    mask = dynamic_mask.to(sin_pred.dtype)
    count = mask.sum()
    err = (sin_pred - torch.sin(heading)) ** 2 + (cos_pred - torch.cos(heading)) ** 2
    total = (err * mask).sum()
    return total / count.clamp(min=1.0)
