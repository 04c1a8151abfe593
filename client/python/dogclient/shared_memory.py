"""Shared memory with a dogserve on the same host (docs/shared-memory.md).

A ``SharedMemoryRegion`` is a sealed memfd of this process, mapped here and registered with the
server (which must run with ``shared-memory: true``): requests put their planes in it and
answers write their labels and planes into it, so neither travels through gRPC. The bytes a
request names must not change until its answer has arrived; the answer's bytes are the client's
to read until it sends another request naming them.
"""

import fcntl
import mmap
import os

import numpy as np

from dog.v1 import grid_pb2, inference_pb2

from .planes import CHANNELS
from .results import InferenceArrays, response_to_arrays


class SharedMemoryRegion:
    """`size` bytes registered under `name` through `client` (a DogClient); use as a context
    manager, or close() it (unregisters, unmaps). Raises grpc.RpcError with the server's reason
    when the registration is refused (FAILED_PRECONDITION: shared memory is off;
    PERMISSION_DENIED: this client is not on the server's host)."""

    def __init__(self, client, name: str, size: int):
        self.client, self.name, self.size = client, name, size
        self._fd = os.memfd_create(name, os.MFD_CLOEXEC | os.MFD_ALLOW_SEALING)
        try:
            os.ftruncate(self._fd, size)
            # The server refuses a file that could shrink under its mapping.
            fcntl.fcntl(self._fd, fcntl.F_ADD_SEALS,
                        fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_SEAL)
            self.buffer = mmap.mmap(self._fd, size)
        except BaseException:
            os.close(self._fd)
            raise
        self.path = f"/proc/{os.getpid()}/fd/{self._fd}"
        try:
            client.register_shared_memory(name, self.path, size)
        except BaseException:
            self.buffer.close()
            os.close(self._fd)
            raise
        self._open = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        if not self._open:
            return
        self._open = False
        try:
            self.client.unregister_shared_memory(self.name)
        finally:
            self.buffer.close()
            os.close(self._fd)

    def ref(self, offset: int) -> grid_pb2.SharedMemoryRef:
        """A reference to `offset` of this region (e.g. for output_shared_memory)."""
        return grid_pb2.SharedMemoryRef(region=self.name, offset=offset)

    def place_planes(self, grid: grid_pb2.DogGrid, offset: int = 0) -> int:
        """Copies the bytes of every plane of `grid` that carries data into the region, one after
        the other from `offset`, and makes the planes refer to them. Returns the offset after the
        last byte. Raises ValueError (changing nothing) when they do not fit."""
        planes = [getattr(grid, c) for c in CHANNELS]
        end = offset + sum(len(p.data) for p in planes)
        if offset < 0 or end > self.size:
            raise ValueError(f"shared memory '{self.name}': {end - offset} plane bytes from "
                             f"offset {offset} do not fit its {self.size} bytes")
        at = offset
        for plane in planes:
            if not plane.data:
                continue
            self.buffer[at:at + len(plane.data)] = plane.data
            plane.shared_memory.CopyFrom(self.ref(at))
            at += len(plane.data)
            plane.ClearField("data")
        return end

    def read(self, ref: grid_pb2.SharedMemoryRef, length: int) -> bytes:
        """The `length` bytes `ref` names. Raises ValueError when it names another region or
        bytes outside this one."""
        if ref.region != self.name:
            raise ValueError(f"shared memory: the reference names region '{ref.region}', "
                             f"not '{self.name}'")
        if ref.offset + length > self.size:
            raise ValueError(f"shared memory '{self.name}': {length} bytes at offset "
                             f"{ref.offset} lie outside its {self.size} bytes")
        return bytes(self.buffer[ref.offset:ref.offset + length])

    def arrays(self, response: inference_pb2.InferenceResponse) -> InferenceArrays:
        """Decodes an answer whose cell data the server wrote into this region (the request
        named output_shared_memory here), like response_to_arrays does an in-band answer."""
        full = inference_pb2.InferenceResponse()
        full.CopyFrom(response)
        cells = response.rows * response.cols
        if response.HasField("labels_shared_memory"):
            full.labels = self.read(response.labels_shared_memory, cells)
        for field in ("dynamic_probability", "orientation"):
            plane = getattr(full, field)
            if full.HasField(field) and plane.HasField("shared_memory"):
                itemsize = {grid_pb2.PLANE_DTYPE_FLOAT32: 4, grid_pb2.PLANE_DTYPE_FLOAT16: 2,
                            grid_pb2.PLANE_DTYPE_UINT8: 1}.get(plane.dtype)
                if itemsize is None:
                    raise ValueError(f"response.{field}.dtype: {plane.dtype} is not FLOAT32, "
                                     "FLOAT16 or UINT8")
                plane.data = self.read(plane.shared_memory, cells * itemsize)
                plane.ClearField("shared_memory")
        return response_to_arrays(full)

    def labels(self, response: inference_pb2.InferenceResponse) -> np.ndarray:
        """The answer's labels (uint8 [rows, cols]) as a view of the region (no copy): valid
        until the region is reused; close() raises BufferError while such a view is alive."""
        ref = response.labels_shared_memory
        if ref.region != self.name:
            raise ValueError(f"response.labels_shared_memory: region '{ref.region}', not "
                             f"'{self.name}'")
        return np.frombuffer(self.buffer, np.uint8, response.rows * response.cols,
                             ref.offset).reshape(response.rows, response.cols)
