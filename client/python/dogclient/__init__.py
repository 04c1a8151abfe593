"""dogclient: a small Python client of dogserve.

The gRPC modules (``dog.v1.*_pb2``) are generated from ``proto/`` at build time (CMake target
``dog_python_stubs``, or ``protoc --python_out --grpc_python_out`` by hand) and must be importable,
e.g. through ``PYTHONPATH``. This package adds typed helpers on top of them:

* ``dogclient.planes``: NumPy arrays <-> ``dog.v1.Plane`` (FLOAT32, FLOAT16, UINT8) and
  ``dog.v1.DogGrid`` (seven channel planes, geometry).
* ``dogclient.results``: ``dog.v1.InferenceResponse`` -> arrays (labels, probability,
  orientation) and plain object records.
* ``dogclient.recording``: reading ``.dogrec`` files (docs/recording-format.md).
* ``dogclient.client``: ``DogClient``, a thin channel + stub wrapper.
* ``dogclient.shared_memory``: ``SharedMemoryRegion``, planes and answers through a sealed memfd
  shared with a dogserve on the same host (docs/shared-memory.md).
"""

from .planes import CHANNELS, grid_from_arrays, grid_to_arrays, plane_from_array, plane_to_array
from .results import DetectedObject, InferenceArrays, response_to_arrays

__all__ = ["CHANNELS", "DetectedObject", "InferenceArrays", "grid_from_arrays", "grid_to_arrays",
           "plane_from_array", "plane_to_array", "response_to_arrays"]
