"""Rotation augmentation (thesis §4.1.4): rotate a DOG frame about the grid centre by a multiple
of 10 degrees, rotating the velocity vectors and covariance matrices with the grid.

Geometry (DESIGN §4): column grows with world +x, row grows with world -y. A rotation by `angle`
(radians, counter-clockwise in the world frame) moves the content at world offset p from the
centre to R p; velocities become R v, covariances R S R^T, headings heading + angle. Sampling is
nearest-neighbour, so masses and labels stay exact values of the source. Cells whose source lies
outside the grid (the corners) are filled as the thesis does: occupancy P(O) = 0.5, i.e.
m(O) = m(F) = 0 (unknown), velocity, variance and covariance 0, label free/unknown.
"""
import functools
import math

import numpy as np

from . import channels as ch
from . import encoding


@functools.lru_cache(maxsize=64)
def source_indices(rows, cols, angle):
    """For every output cell, the row-major source cell index, or -1 outside the grid.
    Cached per (rows, cols, angle): the 36 thesis angles repeat. Read-only result."""
    cy, cx = (rows - 1) / 2.0, (cols - 1) / 2.0
    r, c = np.meshgrid(np.arange(rows, dtype=np.float64), np.arange(cols, dtype=np.float64),
                       indexing="ij")
    # Output cell -> world offset q = (x, y); source p = R^T q.
    qx, qy = c - cx, -(r - cy)
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    px = cos_a * qx + sin_a * qy
    py = -sin_a * qx + cos_a * qy
    src_c = np.rint(px + cx).astype(np.int64)
    src_r = np.rint(cy - py).astype(np.int64)
    inside = (src_r >= 0) & (src_r < rows) & (src_c >= 0) & (src_c < cols)
    idx = np.where(inside, src_r * cols + src_c, -1)
    idx.setflags(write=False)
    return idx


def rotate_frame(planes, labels=None, heading=None, angle=0.0, window=None):
    """Rotates one frame. planes: [7, H, W] float; labels: [H, W] uint8; heading: [H, W] radians.
    `window` = (row0, col0, rows, cols) returns only that part of the rotated frame (a training
    crop) without computing the rest.

    Returns (planes, labels, heading) rotated; absent inputs come back as None.
    """
    _, rows, cols = planes.shape
    idx = source_indices(rows, cols, angle)
    if window is not None:
        r0, c0, h, w = window
        idx = idx[r0:r0 + h, c0:c0 + w]
    out_rows, out_cols = idx.shape
    inside = idx >= 0
    flat_idx = np.where(inside, idx, 0).ravel()

    def gather(plane, fill):
        out = plane.reshape(plane.shape[:-2] + (-1,))[..., flat_idx]
        out = out.reshape(plane.shape[:-2] + (out_rows, out_cols))
        return np.where(inside, out, fill).astype(plane.dtype)

    out = gather(np.asarray(planes), 0.0).astype(np.float32)
    rotate_vectors(out, math.cos(angle), math.sin(angle), channel_axis=0)

    out_labels = gather(labels, ch.FREE_OR_UNKNOWN) if labels is not None else None
    out_heading = None
    if heading is not None:
        rotated = gather(heading, 0.0).astype(np.float64) + angle
        wrapped = np.arctan2(np.sin(rotated), np.cos(rotated))
        if out_labels is not None:
            wrapped = np.where(out_labels == ch.DYNAMIC, wrapped, 0.0)
        out_heading = wrapped.astype(heading.dtype)
    return out, out_labels, out_heading


def rotate_vectors(planes, cos_a, sin_a, channel_axis):
    """In place: v -> R v and S -> R S R^T (S = [[var_vx, cov], [cov, var_vy]]) for float32
    planes (NumPy array or PyTorch tensor) whose channels lie along `channel_axis`. cos_a and
    sin_a are scalars or broadcast against one channel plane (per-sample angles of a batch)."""
    def channel(c):
        index = [slice(None)] * planes.ndim
        index[channel_axis] = c
        return tuple(index)

    vx, vy = planes[channel(ch.VEL_X)] * 1, planes[channel(ch.VEL_Y)] * 1
    planes[channel(ch.VEL_X)] = cos_a * vx - sin_a * vy
    planes[channel(ch.VEL_Y)] = sin_a * vx + cos_a * vy
    a, d, b = (planes[channel(c)] * 1 for c in (ch.VAR_VX, ch.VAR_VY, ch.COV_VXY))
    cc, ss, cs = cos_a * cos_a, sin_a * sin_a, cos_a * sin_a
    maximum = encoding.array_ops(planes).maximum
    planes[channel(ch.VAR_VX)] = maximum(cc * a - 2 * cs * b + ss * d, 0.0)
    planes[channel(ch.VAR_VY)] = maximum(ss * a + 2 * cs * b + cc * d, 0.0)
    planes[channel(ch.COV_VXY)] = cs * (a - d) + (cc - ss) * b


def rotation_angles(step_deg=10):
    """The thesis' augmentation angles: 0, 10, ..., 350 degrees, in radians."""
    return [math.radians(a) for a in range(0, 360, step_deg)]
