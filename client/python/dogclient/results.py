"""dog.v1.InferenceResponse -> NumPy arrays and plain object records."""

import dataclasses
import math
from typing import List, Optional, Tuple

import numpy as np

from dog.v1 import inference_pb2

from .planes import plane_to_array

FREE_OR_UNKNOWN, STATIC, DYNAMIC = 0, 1, 2  # dog.v1.CellClass


@dataclasses.dataclass
class DetectedObject:
    id: int
    hull: List[Tuple[float, float]]  # world metres, counter-clockwise, through cell centres
    centroid: Tuple[float, float]
    cell_count: int
    mean_velocity: Tuple[float, float]
    heading_velocity_rad: float
    heading_cnn_rad: Optional[float]  # Orient only
    score: float

    @property
    def speed_mps(self) -> float:
        return math.hypot(*self.mean_velocity)


@dataclasses.dataclass
class InferenceArrays:
    labels: np.ndarray                          # uint8 [rows, cols], dog.v1.CellClass
    dynamic_probability: Optional[np.ndarray]   # float32 [rows, cols]; None for Baseline
    orientation: Optional[np.ndarray]           # float32 [rows, cols] radians; None unless asked
    objects: List[DetectedObject]


def response_to_arrays(response: inference_pb2.InferenceResponse) -> InferenceArrays:
    """Decodes a response. Raises ValueError when labels or a plane do not match rows x cols."""
    rows, cols = response.rows, response.cols
    if len(response.labels) != rows * cols:
        raise ValueError(f"response.labels: {len(response.labels)} bytes, expected {rows * cols}")
    labels = np.frombuffer(response.labels, np.uint8).reshape(rows, cols).copy()
    probability = (plane_to_array(response.dynamic_probability, rows, cols)
                   if response.HasField("dynamic_probability") else None)
    orientation = (plane_to_array(response.orientation, rows, cols)
                   if response.HasField("orientation") else None)
    objects = [DetectedObject(
        id=o.id, hull=[(p.x_m, p.y_m) for p in o.hull], centroid=(o.centroid.x_m, o.centroid.y_m),
        cell_count=o.cell_count, mean_velocity=(o.mean_velocity.vx_mps, o.mean_velocity.vy_mps),
        heading_velocity_rad=o.heading_velocity_rad,
        heading_cnn_rad=o.heading_cnn_rad if o.HasField("heading_cnn_rad") else None,
        score=o.score) for o in response.objects]
    return InferenceArrays(labels, probability, orientation, objects)
