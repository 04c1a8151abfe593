"""NumPy arrays <-> dog.v1.Plane and dog.v1.DogGrid.

A plane holds rows * cols little-endian values, row-major: FLOAT32 (4 bytes), FLOAT16 (2 bytes) or
UINT8 q with value = offset + scale * q (thesis §3.1.2). A DogGrid carries the seven channels of
``CHANNELS`` plus its geometry (see proto/dog/v1/grid.proto for the grid frame).
"""

from typing import Dict, Mapping, Optional, Tuple

import numpy as np

from dog.v1 import grid_pb2

# Channel order of DogGrid (and of the training pipeline's planes.npy).
CHANNELS: Tuple[str, ...] = ("occ_mass", "free_mass", "vel_x", "vel_y", "var_vx", "var_vy",
                             "cov_vxy")

_FLOAT_DTYPES = {grid_pb2.PLANE_DTYPE_FLOAT32: np.dtype("<f4"),
                 grid_pb2.PLANE_DTYPE_FLOAT16: np.dtype("<f2")}


def plane_from_array(values: np.ndarray, dtype: int = grid_pb2.PLANE_DTYPE_FLOAT32,
                     scale: Optional[float] = None,
                     offset: Optional[float] = None) -> grid_pb2.Plane:
    """A 2-D array as a Plane of `dtype` (a dog.v1.PlaneDtype value).

    UINT8: q = round((v - offset) / scale) clipped to [0, 255]; without scale/offset the range of
    `values` is spread over 0..255 (offset = min, scale = (max - min) / 255, or 1 when constant).
    Raises ValueError for a non-2-D or non-finite array, an unknown dtype or scale <= 0.
    """
    values = np.asarray(values)
    if values.ndim != 2:
        raise ValueError(f"plane_from_array: values must be 2-D [rows, cols], got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("plane_from_array: values must be finite")
    if dtype in _FLOAT_DTYPES:
        data = np.ascontiguousarray(values, dtype=_FLOAT_DTYPES[dtype]).tobytes()
        return grid_pb2.Plane(dtype=dtype, data=data)
    if dtype != grid_pb2.PLANE_DTYPE_UINT8:
        raise ValueError(f"plane_from_array: dtype {dtype} is not FLOAT32, FLOAT16 or UINT8")
    v = values.astype(np.float64)
    if offset is None:
        offset = float(v.min()) if v.size else 0.0
    if scale is None:
        span = (float(v.max()) - offset) if v.size else 0.0
        scale = span / 255.0 if span > 0 else 1.0
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"plane_from_array: scale must be finite and > 0, got {scale}")
    q = np.clip(np.rint((v - offset) / scale), 0, 255).astype(np.uint8)
    return grid_pb2.Plane(dtype=dtype, data=q.tobytes(), scale=scale, offset=offset)


def plane_to_array(plane: grid_pb2.Plane, rows: int, cols: int) -> np.ndarray:
    """A Plane as a float32 [rows, cols] array (UINT8 dequantised). Raises ValueError naming the
    problem when the dtype is unset/unknown or the byte count does not match rows * cols."""
    if plane.dtype in _FLOAT_DTYPES:
        np_dtype = _FLOAT_DTYPES[plane.dtype]
    elif plane.dtype == grid_pb2.PLANE_DTYPE_UINT8:
        np_dtype = np.dtype(np.uint8)
    else:
        raise ValueError(f"plane.dtype: {plane.dtype} is not FLOAT32, FLOAT16 or UINT8")
    expected = rows * cols * np_dtype.itemsize
    if len(plane.data) != expected:
        raise ValueError(f"plane.data: {len(plane.data)} bytes, expected {expected} "
                         f"({rows} x {cols} x {np_dtype.itemsize})")
    values = np.frombuffer(plane.data, dtype=np_dtype).reshape(rows, cols)
    if plane.dtype == grid_pb2.PLANE_DTYPE_UINT8:
        return (plane.offset + plane.scale * values.astype(np.float32)).astype(np.float32)
    return values.astype(np.float32)


def grid_from_arrays(channels, cell_size_m: float = 0.15, frame_index: int = 0,
                     timestamp_us: int = 0, origin: Optional[Tuple[float, float]] = None,
                     dtype: int = grid_pb2.PLANE_DTYPE_FLOAT32,
                     source_id: str = "") -> grid_pb2.DogGrid:
    """A DogGrid from a [7, rows, cols] array (CHANNELS order) or a mapping channel -> [rows,
    cols]. `origin` is the world position of the top-left corner of cell (0, 0); by default the
    grid is centred on the world origin. Every plane is written as `dtype`."""
    if isinstance(channels, Mapping):
        missing = [c for c in CHANNELS if c not in channels]
        if missing:
            raise ValueError(f"grid_from_arrays: channels missing: {', '.join(missing)}")
        stack = [np.asarray(channels[c]) for c in CHANNELS]
    else:
        array = np.asarray(channels)
        if array.ndim != 3 or array.shape[0] != len(CHANNELS):
            raise ValueError(f"grid_from_arrays: expected [7, rows, cols], got {array.shape}")
        stack = list(array)
    rows, cols = stack[0].shape
    for name, plane in zip(CHANNELS, stack):
        if plane.shape != (rows, cols):
            raise ValueError(f"grid_from_arrays: {name} is {plane.shape}, expected {(rows, cols)}")
    if origin is None:
        origin = (-cols * cell_size_m / 2.0, rows * cell_size_m / 2.0)
    grid = grid_pb2.DogGrid(rows=rows, cols=cols, cell_size_m=cell_size_m,
                            frame_index=frame_index, timestamp_us=timestamp_us,
                            source_id=source_id,
                            origin=grid_pb2.Point2D(x_m=origin[0], y_m=origin[1]))
    for name, plane in zip(CHANNELS, stack):
        getattr(grid, name).CopyFrom(plane_from_array(plane, dtype))
    return grid


def grid_to_arrays(grid: grid_pb2.DogGrid) -> Dict[str, np.ndarray]:
    """The seven channels of a DogGrid as float32 [rows, cols] arrays, keyed by CHANNELS name."""
    return {name: plane_to_array(getattr(grid, name), grid.rows, grid.cols) for name in CHANNELS}
