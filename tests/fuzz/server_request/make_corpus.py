#!/usr/bin/env python3
"""Writes the committed seed corpus of server_request_fuzzer (hand-encoded protobuf, no deps).

Run from this folder: python3 make_corpus.py. Seeds: valid small Baseline requests in every
dtype, a scene with a moving object, a Stream frame per task, requests of the fixture CNN's
grid size (60 x 90), and classic malformed inputs.
"""
import math
import os
import struct


def varint(n):
    out = b""
    n &= (1 << 64) - 1
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out += bytes([b | 0x80])
        else:
            return out + bytes([b])


def key(field, wire_type):
    return varint((field << 3) | wire_type)


def f_varint(field, n):
    return key(field, 0) + varint(n)


def f_bytes(field, payload):
    return key(field, 2) + varint(len(payload)) + payload


def f_float(field, x):
    return key(field, 5) + struct.pack("<f", x)


def plane(values, dtype=1, scale=None, offset=0.0):
    if dtype == 1:
        data = b"".join(struct.pack("<f", v) for v in values)
    elif dtype == 2:
        data = b"".join(struct.pack("<e", v) for v in values)
    else:
        scale = scale or 1.0 / 255
        data = bytes(max(0, min(255, round((v - offset) / scale))) for v in values)
    msg = f_varint(1, dtype) + f_bytes(2, data)
    if dtype == 3:
        msg += f_float(3, scale) + f_float(4, offset)
    return msg


def grid(rows, cols, channels, dtype=1, drop=None):
    msg = f_varint(1, rows) + f_varint(2, cols) + f_float(3, 0.15) + f_varint(5, 7)
    for i, values in enumerate(channels):
        if drop == i:
            continue
        msg += f_bytes(10 + i, plane(values, dtype))
    return msg


def scene(rows, cols, moving=True):
    n = rows * cols
    occ, free, vx, vy, varx, vary, cov = ([0.0] * n for _ in range(7))
    for i in range(n):
        free[i] = 0.9
    for r in range(1, min(rows, 4)):
        for c in range(1, min(cols, 5)):
            i = r * cols + c
            occ[i], free[i] = 0.95, 0.0
            vx[i] = 5.0 if moving else 0.05
            varx[i] = vary[i] = 0.1
    return [occ, free, vx, vy, varx, vary, cov]


def shared_grid(rows, cols, region=b"r", start=0, dtype=3):
    """Planes that refer to shared memory region `region` (zeros in the harness), one after the
    other from `start`."""
    size = rows * cols * {1: 4, 2: 2, 3: 1}[dtype]
    msg = f_varint(1, rows) + f_varint(2, cols) + f_float(3, 0.15) + f_varint(5, 8)
    for i in range(7):
        ref = f_bytes(1, region) + f_varint(2, start + i * size)
        p = f_varint(1, dtype) + f_bytes(5, ref)
        if dtype == 3:
            p += f_float(3, 1.0 / 255) + f_float(4, 0.0)
        msg += f_bytes(10 + i, p)
    return msg


def output_ref(offset, region=b"r"):
    return f_bytes(11, f_bytes(1, region) + f_varint(2, offset))


def request(grid_msg, extra=b""):
    return f_bytes(3, grid_msg) + extra


def stream(seq, task, req, latest=False):
    return f_varint(1, seq) + f_varint(2, task) + f_bytes(3, req) + (f_varint(4, 1) if latest else b"")


seeds = {
    "baseline_f32_6x8": request(grid(6, 8, scene(6, 8))),
    "baseline_f16_6x8": request(grid(6, 8, scene(6, 8), dtype=2)),
    "baseline_u8_6x8": request(grid(6, 8, scene(6, 8), dtype=3)),
    "baseline_static_5x5": request(grid(5, 5, scene(5, 5, moving=False))),
    "thresholds_and_clustering": request(
        grid(6, 8, scene(6, 8)),
        f_bytes(7, f_float(1, 0.8) + f_float(2, 2.0)) + f_bytes(9, f_float(1, 1.5) + f_varint(2, 1))),
    "threshold_nan": request(grid(4, 4, scene(4, 4)), f_bytes(7, f_float(1, math.nan))),
    "missing_plane": request(grid(4, 4, scene(4, 4), drop=6)),
    "rows_zero": request(f_varint(1, 0) + f_varint(2, 4) + f_float(3, 0.15)),
    "huge_header_tiny_planes": request(f_varint(1, 4096) + f_varint(2, 4096) + f_float(3, 0.15) +
                                       b"".join(f_bytes(10 + i, plane([0.0])) for i in range(7))),
    "nan_velocity": request(grid(3, 3, [[0.0] * 9, [0.0] * 9, [math.nan] * 9] + [[0.0] * 9] * 4)),
    "unknown_dtype": request(f_varint(1, 1) + f_varint(2, 1) + f_float(3, 0.15) +
                             b"".join(f_bytes(10 + i, f_varint(1, 7) + f_bytes(2, b"\0" * 4))
                                      for i in range(7))),
    "stream_baseline": stream(1, 3, request(grid(6, 8, scene(6, 8))), latest=True),
    "stream_segment": stream(2, 1, request(grid(6, 8, scene(6, 8)))),
    "stream_unspecified": stream(3, 0, request(grid(2, 2, scene(2, 2)))),
    # The fixture CNN (alex_fcn4s_orient, 60 x 90): Segment with every response option, and an
    # Orient stream frame naming the model with a decision threshold.
    "segment_u8_60x90": request(
        grid(60, 90, scene(60, 90), dtype=3),
        f_varint(4, 2) + f_varint(6, 1) + f_varint(10, 1)),
    "stream_orient_u8_60x90": stream(4, 2, request(
        grid(60, 90, scene(60, 90), dtype=3), f_bytes(1, b"fixture") + f_float(8, 0.3))),
    # Shared memory (region "r" of 256 KiB in the harness): planes and the answer in the region,
    # a reference outside it, an unknown region, an answer that does not fit.
    "shared_u8_6x8": request(shared_grid(6, 8), output_ref(7 * 48)),
    "shared_f32_60x90_segment": request(
        shared_grid(60, 90, dtype=1), f_varint(4, 1) + f_varint(6, 1) + output_ref(7 * 5400 * 4)),
    "shared_u8_60x90_orient": stream(5, 2, request(
        shared_grid(60, 90), f_bytes(1, b"fixture") + f_varint(6, 1) + output_ref(100000))),
    "shared_offset_outside": request(shared_grid(6, 8, start=(256 << 10) - 100)),
    "shared_unknown_region": request(shared_grid(6, 8, region=b"nope")),
    "shared_output_no_room": request(shared_grid(6, 8), output_ref((256 << 10) - 10)),
    "garbage": bytes(range(256)),
    "empty": b"",
}

os.makedirs("corpus", exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join("corpus", name), "wb") as f:
        f.write(data)
print(f"wrote {len(seeds)} seeds")
