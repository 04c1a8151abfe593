"""Rotation augmentation (thesis §4.1.4): rotate a DOG frame about the grid centre by a multiple
of 10 degrees, rotating the velocity vectors and covariance matrices with the grid.

Geometry (DESIGN §4): column grows with world +x, row grows with world -y. A rotation by `angle`
(radians, counter-clockwise in the world frame) moves the content at world offset p from the
centre to R p; velocities become R v, covariances R S R^T, headings heading + angle. Sampling is
nearest-neighbour, so masses and labels stay exact values of the source. Cells whose source lies
outside the grid (the corners) are filled as the thesis does: occupancy P(O) = 0.5, i.e.
m(O) = m(F) = 0 (unknown), velocity, variance and covariance 0, label free/unknown.
"""
import math

import numpy as np

from . import channels as ch


def source_indices(rows, cols, angle):
    """For every output cell, the row-major source cell index, or -1 outside the grid."""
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
    return np.where(inside, src_r * cols + src_c, -1)


def rotate_frame(planes, labels=None, heading=None, angle=0.0):
    """Rotates one frame. planes: [7, H, W] float; labels: [H, W] uint8; heading: [H, W] radians.

    Returns (planes, labels, heading) rotated; absent inputs come back as None.
    """
    _, rows, cols = planes.shape
    idx = source_indices(rows, cols, angle)
    inside = idx >= 0
    flat_idx = np.where(inside, idx, 0).ravel()

    def gather(plane, fill):
        out = plane.reshape(-1)[flat_idx].reshape(rows, cols)
        return np.where(inside, out, fill).astype(plane.dtype)

    out = np.stack([gather(planes[k], 0.0) for k in range(ch.NUM_CHANNELS)])
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    vx, vy = out[ch.VEL_X].astype(np.float64), out[ch.VEL_Y].astype(np.float64)
    out[ch.VEL_X] = cos_a * vx - sin_a * vy
    out[ch.VEL_Y] = sin_a * vx + cos_a * vy
    a, d, b = (out[ch.VAR_VX].astype(np.float64), out[ch.VAR_VY].astype(np.float64),
               out[ch.COV_VXY].astype(np.float64))
    # R S R^T for S = [[a, b], [b, d]].
    out[ch.VAR_VX] = cos_a * cos_a * a - 2 * cos_a * sin_a * b + sin_a * sin_a * d
    out[ch.VAR_VY] = sin_a * sin_a * a + 2 * cos_a * sin_a * b + cos_a * cos_a * d
    out[ch.COV_VXY] = cos_a * sin_a * (a - d) + (cos_a * cos_a - sin_a * sin_a) * b
    out[ch.VAR_VX] = np.maximum(out[ch.VAR_VX], 0.0)
    out[ch.VAR_VY] = np.maximum(out[ch.VAR_VY], 0.0)

    out_labels = gather(labels, ch.FREE_OR_UNKNOWN) if labels is not None else None
    out_heading = None
    if heading is not None:
        rotated = gather(heading, 0.0).astype(np.float64) + angle
        wrapped = np.arctan2(np.sin(rotated), np.cos(rotated))
        if out_labels is not None:
            wrapped = np.where(out_labels == ch.DYNAMIC, wrapped, 0.0)
        out_heading = wrapped.astype(heading.dtype)
    return out, out_labels, out_heading


def rotation_angles(step_deg=10):
    """The thesis' augmentation angles: 0, 10, ..., 350 degrees, in radians."""
    return [math.radians(a) for a in range(0, 360, step_deg)]
