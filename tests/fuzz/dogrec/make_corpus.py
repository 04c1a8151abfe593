#!/usr/bin/env python3
"""Regenerates the committed seed corpus of dogrec_fuzzer (run from the repository root).

Writes a small valid recording (header, two 2x2 frames with ground truth and a result, real
dog.v1 payloads encoded by `protoc --encode`), the same recording truncated inside its last
record, one with a bit flipped in a payload, and one with an oversized length field.
Framing as in docs/recording-format.md: magic, then [u32 len LE][u32 CRC-32 LE][u8 type][payload].
"""
import pathlib
import struct
import subprocess
import zlib

ROOT = pathlib.Path(__file__).resolve().parents[3]
OUT = pathlib.Path(__file__).resolve().parent / "corpus"
MAGIC = b"DOGREC\x00\x01"
HEADER, GRID, GROUND_TRUTH, RESULT = 1, 2, 3, 4


def encode(message: str, text: str) -> bytes:
    return subprocess.run(
        ["protoc", f"--proto_path={ROOT / 'proto'}", f"--encode={message}",
         "dog/v1/recording.proto", "dog/v1/grid.proto", "dog/v1/ground_truth.proto",
         "dog/v1/inference.proto"],
        input=text.encode(), stdout=subprocess.PIPE, check=True, cwd=ROOT).stdout


def record(kind: int, payload: bytes) -> bytes:
    crc = zlib.crc32(bytes([kind]) + payload) & 0xFFFFFFFF
    return struct.pack("<IIB", len(payload), crc, kind) + payload


def plane(values: bytes) -> str:
    escaped = "".join(f"\\{b:03o}" for b in values)
    return f'{{ dtype: PLANE_DTYPE_UINT8 data: "{escaped}" scale: 0.00392157 offset: 0 }}'


def grid(frame: int) -> bytes:
    occ = bytes([250, 250, 0, 10])
    free = bytes([0, 0, 230, 0])
    zero = bytes(4)
    text = (f"rows: 2 cols: 2 cell_size_m: 0.15 timestamp_us: {100000 * frame} "
            f"frame_index: {frame} source_id: \"seed\" ego_pose {{ x_m: {0.5 * frame} }} "
            f"origin {{ x_m: -0.15 y_m: 0.15 }} "
            f"occ_mass: {plane(occ)} free_mass: {plane(free)} vel_x: {plane(bytes([200, 0, 0, 0]))} "
            f"vel_y: {plane(zero)} var_vx: {plane(bytes([5, 5, 0, 0]))} "
            f"var_vy: {plane(bytes([5, 5, 0, 0]))} cov_vxy: {plane(zero)}")
    return encode("dog.v1.DogGrid", text)


def main() -> None:
    header = encode("dog.v1.RecordingHeader",
                    'format_version: 1 producer: "make_corpus.py" scenario: "seed" seed: 7')
    body = record(HEADER, header)
    for frame in range(2):
        body += record(GRID, grid(frame))
        body += record(GROUND_TRUTH, encode(
            "dog.v1.GroundTruth",
            f'frame_index: {frame} rows: 2 cols: 2 cell_class: "\\002\\002\\000\\001"'))
        body += record(RESULT, encode(
            "dog.v1.InferenceResponse",
            f'task: TASK_BASELINE frame_index: {frame} rows: 2 cols: 2 labels: "\\002\\002\\000\\001" '
            'objects { id: 1 cell_count: 2 heading_velocity_rad: 0 }'))
    valid = MAGIC + body
    OUT.mkdir(exist_ok=True)
    (OUT / "valid.dogrec").write_bytes(valid)
    (OUT / "truncated.dogrec").write_bytes(valid[:-7])
    flipped = bytearray(valid)
    flipped[len(MAGIC) + 9 + 3] ^= 0x10  # inside the header record's payload
    (OUT / "bitflip.dogrec").write_bytes(bytes(flipped))
    (OUT / "oversized.dogrec").write_bytes(MAGIC + struct.pack("<IIB", 0xFFFFFFF0, 0, GRID) + b"x")


if __name__ == "__main__":
    main()
