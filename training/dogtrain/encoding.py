"""The thesis' CNN input encodings 1-5 (§3.1.1) with range [-t, t] and 8-bit discretisation
(§3.1.2). A vectorised port of core/grid/encoding (EncodeCell is the reference); a test compares
the two on the same grids.

Channel order is B-G-R as in the thesis:
  1: Occ_free - v_x - v_y             2: Occ_free - v_x,norm - v_y,norm
  3: Occ_nonfree - v_x,norm - v_y,norm
  4: Occ_free - v_overall - Var_overall   5: Occ_free - v_overall - m
Every output channel lies in [0, 1]; with discretize the value is round(255 x) / 255.
The functions take NumPy arrays or PyTorch tensors (on any device, for batches assembled on a
GPU: dogtrain.resident) and return the same kind; both run the same float32 operations in the
same order, so they give the same values.
"""
import types

import numpy as np
import torch

from . import channels as ch

SINGULAR_DETERMINANT = 1e-9
_FLOAT32_TINY = float(np.finfo(np.float32).tiny)

_NUMPY = types.SimpleNamespace(
    where=np.where, sqrt=np.sqrt, clip=np.clip, maximum=np.maximum, round=np.round,
    stack=lambda xs, axis: np.stack(xs, axis=axis),
    float32=lambda x: np.asarray(x, dtype=np.float32),
    float64=lambda x: np.asarray(x, dtype=np.float64))
_TORCH = types.SimpleNamespace(
    where=torch.where, sqrt=torch.sqrt, clip=torch.clamp, round=torch.round,
    maximum=lambda x, low: torch.clamp(x, min=low),
    stack=lambda xs, axis: torch.stack(xs, dim=axis),
    float32=lambda x: x.float(), float64=lambda x: x.double())


def array_ops(x):
    """The element-wise operations for `x`'s kind: NumPy for arrays, PyTorch for tensors."""
    return _TORCH if isinstance(x, torch.Tensor) else _NUMPY


def pignistic_occupancy(occ, free):
    """BetP(O) = m(O) + (1 - m(O) - m(F)) / 2."""
    return occ + 0.5 * (1.0 - occ - free)


def occupied_mask(planes, threshold=ch.DEFAULT_OCCUPANCY_THRESHOLD):
    """BetP(O) >= threshold per cell of raw planes [..., 7, H, W] (the cells evaluation counts)."""
    return pignistic_occupancy(planes[..., ch.OCC_MASS, :, :],
                               planes[..., ch.FREE_MASS, :, :]) >= threshold


def mahalanobis_distance(vx, vy, var_vx, var_vy, cov):
    """m = sqrt(v^T Sigma^-1 v); 0 where Sigma is singular or not positive definite."""
    xp = array_ops(vx)
    vx, vy = xp.float64(vx), xp.float64(vy)
    a, d, b = xp.float64(var_vx), xp.float64(var_vy), xp.float64(cov)
    det = a * d - b * b
    scale = xp.maximum(a * d, _FLOAT32_TINY)
    ok = (a > 0) & (d > 0) & (det > SINGULAR_DETERMINANT * scale)
    safe_det = xp.where(ok, det, 1.0)
    m2 = (d * vx * vx - 2.0 * b * vx * vy + a * vy * vy) / safe_det
    return xp.float32(xp.where(ok, xp.sqrt(xp.maximum(m2, 0.0)), 0.0))


def _normalized(xp, v, var):
    safe = xp.where(var > 0, var, 1.0)
    return xp.where(var > 0, v / xp.sqrt(safe), 0.0)


def normalized(v, var):
    """v / sqrt(var) per cell, 0 where var <= 0: the thesis' normalised velocity (encodings 2, 3)."""
    return _normalized(array_ops(v), v, var)


def _range(xp, x, t):
    return (xp.clip(x, -t, t) + t) / (2.0 * t)


def encode(planes, combination, range_t, discretize=True):
    """planes: float array or tensor [..., 7, H, W] (raw DOG channels). Returns float32
    [..., 3, H, W] of the same kind (and device)."""
    if combination not in (1, 2, 3, 4, 5):
        raise ValueError(f"combination: expected 1..5, got {combination}")
    if not (np.isfinite(range_t) and range_t > 0):
        raise ValueError(f"range_t: expected a finite value > 0, got {range_t}")
    xp = array_ops(planes)
    p = xp.float32(planes)
    occ, free = p[..., ch.OCC_MASS, :, :], p[..., ch.FREE_MASS, :, :]
    vx, vy = p[..., ch.VEL_X, :, :], p[..., ch.VEL_Y, :, :]
    var_x, var_y, cov = p[..., ch.VAR_VX, :, :], p[..., ch.VAR_VY, :, :], p[..., ch.COV_VXY, :, :]
    t = np.float32(range_t) if xp is _NUMPY else float(range_t)
    occ_free = pignistic_occupancy(occ, free)
    if combination == 1:
        c0, c1, c2 = occ_free, _range(xp, vx, t), _range(xp, vy, t)
    elif combination in (2, 3):
        c0 = occ_free if combination == 2 else 0.5 + 0.5 * occ
        c1 = _range(xp, _normalized(xp, vx, var_x), t)
        c2 = _range(xp, _normalized(xp, vy, var_y), t)
    else:
        c0 = occ_free
        c1 = _range(xp, xp.sqrt(vx * vx + vy * vy), t)
        if combination == 4:
            c2 = _range(xp, var_x + 2.0 * cov + var_y, t)
        else:
            c2 = _range(xp, mahalanobis_distance(vx, vy, var_x, var_y, cov), t)
    out = xp.float32(xp.stack([xp.clip(c0, 0.0, 1.0), c1, c2], axis=-3))
    if discretize:
        out = xp.round(out * 255.0) / 255.0
    return xp.float32(out)


def padding_value(combination, range_t, discretize=True):
    """[3] encoding of a cell without information (m(O) = m(F) = 0, no velocity, no variance):
    what the engine writes outside the grid when it pads to the stride (core/engine
    PaddingValue), so the border looks like unknown space."""
    return encode(np.zeros((ch.NUM_CHANNELS, 1, 1), np.float32), combination, range_t,
                  discretize)[:, 0, 0]


def pad_encoded(x, stride, value):
    """Pads encoded planes [3, H, W] bottom/right to multiples of `stride` with `value` [3]."""
    rows, cols = x.shape[1:]
    pr, pc = (-rows) % stride, (-cols) % stride
    if pr == 0 and pc == 0:
        return x
    out = np.empty((x.shape[0], rows + pr, cols + pc), np.float32)
    out[:] = np.asarray(value, np.float32)[:, None, None]
    out[:, :rows, :cols] = x
    return out
