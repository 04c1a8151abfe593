#!/usr/bin/env python3
"""Writes the seed corpus for fuzz_grid_planes (input layout: see fuzz_grid_planes.cc).

Run from this directory: python3 make_corpus.py. Deterministic; the output is committed.
"""
import os
import struct

FLOAT32, FLOAT16, UINT8 = 1, 2, 3
EXACT = 0x10


def header(rows, cols, dtype, flags, scale=0.0, offset=0.0, t=10.0):
    return bytes([rows - 1, cols - 1, dtype, flags]) + struct.pack("<fff", scale, offset, t)


def planes_f32(rows, cols, cell):
    """cell(channel, index) -> float; seven planes, channel order."""
    n = rows * cols
    return b"".join(struct.pack("<%df" % n, *[cell(c, i) for i in range(n)]) for c in range(7))


def valid_cell(c, i):
    # occ, free, vx, vy, var_vx, var_vy, cov
    return [0.6, 0.3, 3.0 - i, 1.5 * i, 0.5, 0.25, 0.1][c]


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
    os.makedirs(out, exist_ok=True)
    seeds = {
        # A valid 2x3 FLOAT32 grid, encoding 5 with 8-bit discretisation.
        "valid_f32_2x3": header(2, 3, FLOAT32, EXACT | 0x8 | 5) + planes_f32(2, 3, valid_cell),
        # The same as FLOAT16 (1.0 = 0x3c00 for every value: masses sum to 2 -> invalid).
        "f16_ones_2x2": header(2, 2, FLOAT16, EXACT | 1) + b"\x00\x3c" * (4 * 7),
        # FLOAT16 zeros plus NaN / inf / subnormal patterns in the velocity planes.
        "f16_specials_1x4": header(1, 4, FLOAT16, EXACT | 2)
        + b"\x00\x00" * 8
        + b"\x00\x7e\x00\x7c\x00\xfc\x01\x00"
        + b"\x00\x00" * 16,
        # UINT8 with scale 1/255 over [0, 1]: q = 0 everywhere is a valid all-unknown grid.
        "u8_zero_3x3": header(3, 3, UINT8, EXACT | 0x8 | 3, 1.0 / 255.0, 0.0, 5.0) + b"\x00" * 63,
        # UINT8 with a bad scale (0): rejected.
        "u8_bad_scale": header(2, 2, UINT8, EXACT | 4, 0.0, 0.0) + b"\x10" * 28,
        # Truncated payload: the byte count check fires.
        "f32_truncated": header(4, 4, FLOAT32, 1) + b"\x00" * 100,
        # Unspecified and unknown dtypes.
        "dtype_unspecified": header(1, 1, 0, 1) + b"\x00" * 28,
        "dtype_unknown": header(1, 1, 9, 1) + b"\x00" * 28,
        # Negative variance and mass sum > 1 (ValidateGrid rejects).
        "f32_negative_variance": header(1, 2, FLOAT32, EXACT | 1)
        + planes_f32(1, 2, lambda c, i: [0.2, 0.2, 1.0, 1.0, -1.0, 1.0, 0.0][c]),
        # Invalid encoding settings on a valid grid (combination 0, t negative).
        "f32_bad_encoding": header(1, 1, FLOAT32, EXACT | 0, t=-1.0)
        + planes_f32(1, 1, valid_cell),
    }
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
