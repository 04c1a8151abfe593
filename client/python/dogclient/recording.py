"""Reading .dogrec recordings (docs/recording-format.md): the 8-byte magic "DOGREC\\0\\1", then
records [u32 length LE][u32 CRC-32 of type byte + payload, LE][u8 type][payload]."""

import dataclasses
import struct
import zlib
from typing import Iterator, List, Optional

from dog.v1 import grid_pb2, ground_truth_pb2, inference_pb2, recording_pb2

MAGIC = b"DOGREC\x00\x01"
HEADER, GRID, GROUND_TRUTH, RESULT = 1, 2, 3, 4


@dataclasses.dataclass
class Frame:
    grid: grid_pb2.DogGrid
    truth: Optional[ground_truth_pb2.GroundTruth] = None
    result: Optional[inference_pb2.InferenceResponse] = None


@dataclasses.dataclass
class Recording:
    header: Optional[recording_pb2.RecordingHeader]
    frames: List[Frame]


def records(path: str) -> Iterator[tuple]:
    """(type, payload) per record. Raises ValueError on a bad magic, truncation or CRC error,
    naming the record index."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != MAGIC:
        raise ValueError(f"{path}: not a .dogrec file (bad magic)")
    pos, index = 8, 0
    while pos < len(data):
        if pos + 9 > len(data):
            raise ValueError(f"{path}: record {index}: truncated header")
        length, crc = struct.unpack_from("<II", data, pos)
        body = data[pos + 8:pos + 9 + length]
        if len(body) != length + 1:
            raise ValueError(f"{path}: record {index}: truncated payload")
        if zlib.crc32(body) != crc:
            raise ValueError(f"{path}: record {index}: CRC mismatch")
        yield body[0], body[1:]
        pos += 9 + length
        index += 1


def read(path: str) -> Recording:
    """The whole recording; ground truth and results attach to the grid before them."""
    header, frames = None, []
    for kind, payload in records(path):
        if kind == HEADER:
            header = recording_pb2.RecordingHeader.FromString(payload)
        elif kind == GRID:
            frames.append(Frame(grid_pb2.DogGrid.FromString(payload)))
        elif kind in (GROUND_TRUTH, RESULT):
            if not frames:
                raise ValueError(f"{path}: record type {kind} before the first grid")
            if kind == GROUND_TRUTH:
                frames[-1].truth = ground_truth_pb2.GroundTruth.FromString(payload)
            else:
                frames[-1].result = inference_pb2.InferenceResponse.FromString(payload)
    return Recording(header, frames)
