"""Independent Python re-implementation of the label geometry of client/dogctl/annotation_geometry.h
for the end-to-end checks: server hull (world metres, through cell centres) -> outer-corner
polygon in image pixels, and 'cell centre strictly inside polygon' rasterisation."""

import math

import numpy as np


def world_to_pixel(grid, x, y):
    return ((x - grid.origin.x_m) / grid.cell_size_m, (grid.origin.y_m - y) / grid.cell_size_m)


def convex_hull(points):
    """Andrew's monotone chain; collinear points dropped."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def corner_polygon(grid, hull):
    """Vertex set (rounded to 1e-6 px) of the convex hull of the hull cells' outer corners."""
    corners = []
    for p in hull:
        px, py = world_to_pixel(grid, p.x_m, p.y_m)
        cx, cy = math.floor(px) + 0.5, math.floor(py) + 0.5
        corners += [(cx + dx, cy + dy) for dx in (-0.5, 0.5) for dy in (-0.5, 0.5)]
    return vertex_set(convex_hull(corners))


def vertex_set(points):
    return frozenset((round(x, 6), round(y, 6)) for x, y in points)


def strictly_inside(polygon, x, y, eps=1e-9):
    """Even-odd rule; points within eps of an edge are outside."""
    n, inside = len(polygon), False
    for i in range(n):
        (x1, y1), (x2, y2) = polygon[i], polygon[(i + 1) % n]
        dx, dy = x2 - x1, y2 - y1
        length = math.hypot(dx, dy)
        t = ((x - x1) * dx + (y - y1) * dy) / (length * length) if length else 0.0
        t = min(1.0, max(0.0, t))
        if math.hypot(x - (x1 + t * dx), y - (y1 + t * dy)) <= eps:
            return False
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * dx / dy:
            inside = not inside
    return inside


def cells_in_polygon(rows, cols, polygon):
    """Boolean [rows, cols]: cell centre strictly inside polygon."""
    out = np.zeros((rows, cols), bool)
    xs, ys = [p[0] for p in polygon], [p[1] for p in polygon]
    for r in range(max(0, int(min(ys))), min(rows, int(math.ceil(max(ys))) + 1)):
        for c in range(max(0, int(min(xs))), min(cols, int(math.ceil(max(xs))) + 1)):
            out[r, c] = strictly_inside(polygon, c + 0.5, r + 0.5)
    return out


def heading_degrees(radians):
    """Whole degrees in (-180, 180], as dogctl's HeadingDegrees."""
    deg = math.remainder(radians * 180.0 / math.pi, 360.0)
    whole = int(math.copysign(math.floor(abs(deg) + 0.5), deg))  # lround: halves away from 0
    return whole + 360 if whole <= -180 else whole
