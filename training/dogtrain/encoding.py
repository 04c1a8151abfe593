"""The thesis' CNN input encodings 1-5 (§3.1.1) with range [-t, t] and 8-bit discretisation
(§3.1.2). A vectorised port of core/grid/encoding (EncodeCell is the reference); a test compares
the two on the same grids.

Channel order is B-G-R as in the thesis:
  1: Occ_free - v_x - v_y             2: Occ_free - v_x,norm - v_y,norm
  3: Occ_nonfree - v_x,norm - v_y,norm
  4: Occ_free - v_overall - Var_overall   5: Occ_free - v_overall - m
Every output channel lies in [0, 1]; with discretize the value is round(255 x) / 255.
"""
import numpy as np

from . import channels as ch

SINGULAR_DETERMINANT = 1e-9


def pignistic_occupancy(occ, free):
    """BetP(O) = m(O) + (1 - m(O) - m(F)) / 2."""
    return occ + 0.5 * (1.0 - occ - free)


def mahalanobis_distance(vx, vy, var_vx, var_vy, cov):
    """m = sqrt(v^T Sigma^-1 v); 0 where Sigma is singular or not positive definite."""
    vx, vy = vx.astype(np.float64), vy.astype(np.float64)
    a, d, b = var_vx.astype(np.float64), var_vy.astype(np.float64), cov.astype(np.float64)
    det = a * d - b * b
    scale = np.maximum(a * d, np.finfo(np.float32).tiny)
    ok = (a > 0) & (d > 0) & (det > SINGULAR_DETERMINANT * scale)
    safe_det = np.where(ok, det, 1.0)
    m2 = (d * vx * vx - 2.0 * b * vx * vy + a * vy * vy) / safe_det
    return np.where(ok, np.sqrt(np.maximum(m2, 0.0)), 0.0).astype(np.float32)


def _normalized(v, var):
    safe = np.where(var > 0, var, 1.0)
    return np.where(var > 0, v / np.sqrt(safe), 0.0)


def _range(x, t):
    return (np.clip(x, -t, t) + t) / (2.0 * t)


def encode(planes, combination, range_t, discretize=True):
    """planes: float array [..., 7, H, W] (raw DOG channels). Returns float32 [..., 3, H, W]."""
    if combination not in (1, 2, 3, 4, 5):
        raise ValueError(f"combination: expected 1..5, got {combination}")
    if not (np.isfinite(range_t) and range_t > 0):
        raise ValueError(f"range_t: expected a finite value > 0, got {range_t}")
    p = np.asarray(planes, dtype=np.float32)
    occ, free = p[..., ch.OCC_MASS, :, :], p[..., ch.FREE_MASS, :, :]
    vx, vy = p[..., ch.VEL_X, :, :], p[..., ch.VEL_Y, :, :]
    var_x, var_y, cov = p[..., ch.VAR_VX, :, :], p[..., ch.VAR_VY, :, :], p[..., ch.COV_VXY, :, :]
    t = np.float32(range_t)
    occ_free = pignistic_occupancy(occ, free)
    if combination == 1:
        c0, c1, c2 = occ_free, _range(vx, t), _range(vy, t)
    elif combination in (2, 3):
        c0 = occ_free if combination == 2 else 0.5 + 0.5 * occ
        c1, c2 = _range(_normalized(vx, var_x), t), _range(_normalized(vy, var_y), t)
    else:
        c0 = occ_free
        c1 = _range(np.sqrt(vx * vx + vy * vy), t)
        if combination == 4:
            c2 = _range(var_x + 2.0 * cov + var_y, t)
        else:
            c2 = _range(mahalanobis_distance(vx, vy, var_x, var_y, cov), t)
    out = np.stack([np.clip(c0, 0.0, 1.0), c1, c2], axis=-3).astype(np.float32)
    if discretize:
        out = np.round(out * 255.0) / 255.0
    return out.astype(np.float32)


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
