#!/usr/bin/env python3
"""Python clients of dogserve through stubs generated from proto/ at build time.

Starts dogserve (DOGSERVE, path of the binary) unless DOGSERVE_ADDRESS names a running one, and
imports the generated modules from DOG_PY_GEN. Checks Baseline's labels cell by cell against the
Nuss decision computed here in Python from the same numbers, ListModels, GetModelInfo, error
reporting for a bad grid, and that grpc.health.v1 reports SERVING.
"""

import math
import os
import struct
import sys
import unittest

sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))

import grpc  # noqa: E402

import dog_e2e  # noqa: E402
from dog.v1 import grid_pb2, inference_pb2, inference_pb2_grpc  # noqa: E402
import health_check_pb2  # noqa: E402
import health_check_pb2_grpc  # noqa: E402

ROWS, COLS = 12, 16
OCC_THRESHOLD, MAHALANOBIS_THRESHOLD = 0.7, 3.0


def scene():
    """Per-cell (occ, free, vx, vy, var_vx, var_vy, cov) for a small hand-made scene."""
    cells = [[(0.0, 0.9, 0.0, 0.0, 0.0, 0.0, 0.0)] * COLS for _ in range(ROWS)]
    for r in range(0, 2):  # unobserved band
        for c in range(COLS):
            cells[r][c] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for r in range(3, 6):  # a car moving along +x at 6 m/s, converged particles
        for c in range(2, 8):
            cells[r][c] = (0.95, 0.0, 6.0, 0.2, 0.1, 0.1, 0.0)
    for r in range(7, 11):  # a wall: occupied, no motion
        for c in range(12, 14):
            cells[r][c] = (0.95, 0.0, 0.03, -0.02, 0.1, 0.1, 0.0)
    for r in range(8, 10):  # clutter: fast mean but huge spread -> static
        for c in range(4, 7):
            cells[r][c] = (0.85, 0.0, 4.0, -3.0, 25.0, 25.0, 0.0)
    cells[11][15] = (0.95, 0.0, -2.0, 2.0, 0.2, 0.3, 0.1)  # a correlated-covariance cell
    return cells


def expected_label(cell):
    occ, free, vx, vy, sxx, syy, sxy = cell
    betp = occ + 0.5 * (1.0 - occ - free)
    if betp < OCC_THRESHOLD:
        return 0
    det = sxx * syy - sxy * sxy
    if sxx <= 0 or syy <= 0 or det <= 1e-9 * max(sxx * syy, 1e-30):
        return 1
    m2 = (syy * vx * vx - 2 * sxy * vx * vy + sxx * vy * vy) / det
    return 2 if math.sqrt(m2) >= MAHALANOBIS_THRESHOLD else 1


def plane(values):
    return grid_pb2.Plane(dtype=grid_pb2.PLANE_DTYPE_FLOAT32,
                          data=struct.pack(f"<{len(values)}f", *values))


def make_grid(cells, frame_index=7):
    flat = [cell for row in cells for cell in row]
    grid = grid_pb2.DogGrid(rows=ROWS, cols=COLS, cell_size_m=0.15, timestamp_us=123456,
                            frame_index=frame_index, source_id="python-test")
    for i, name in enumerate(("occ_mass", "free_mass", "vel_x", "vel_y", "var_vx", "var_vy",
                              "cov_vxy")):
        getattr(grid, name).CopyFrom(plane([cell[i] for cell in flat]))
    return grid


class DogServeTest(unittest.TestCase):
    server = None

    @classmethod
    def setUpClass(cls):
        address = os.environ.get("DOGSERVE_ADDRESS")
        if not address:
            cls.server = dog_e2e.DogServe(dog_e2e.env_path("DOGSERVE")).__enter__()
            address = cls.server.address
        cls.channel = grpc.insecure_channel(address)
        grpc.channel_ready_future(cls.channel).result(timeout=30)
        cls.stub = inference_pb2_grpc.DogInferenceStub(cls.channel)
        cls.health = health_check_pb2_grpc.HealthStub(cls.channel)

    @classmethod
    def tearDownClass(cls):
        cls.channel.close()
        if cls.server is not None:
            cls.server.__exit__(None, None, None)

    def test_health_reports_serving(self):
        reply = self.health.Check(health_check_pb2.HealthCheckRequest(service=""), timeout=10)
        self.assertEqual(reply.status, health_check_pb2.HealthCheckResponse.SERVING)

    def test_baseline_labels_match_the_nuss_decision(self):
        cells = scene()
        reply = self.stub.Baseline(inference_pb2.InferenceRequest(grid=make_grid(cells)),
                                   timeout=10)
        self.assertEqual(reply.task, inference_pb2.TASK_BASELINE)
        self.assertEqual((reply.rows, reply.cols), (ROWS, COLS))
        self.assertEqual((reply.frame_index, reply.timestamp_us), (7, 123456))
        self.assertEqual(len(reply.labels), ROWS * COLS)
        self.assertTrue(set(reply.labels) <= {0, 1, 2}, set(reply.labels))
        expected = bytes(expected_label(cell) for row in cells for cell in row)
        self.assertEqual(expected.count(2), 18 + 1)  # the car and the correlated cell
        for i, (got, want) in enumerate(zip(reply.labels, expected)):
            self.assertEqual(got, want, f"cell (row {i // COLS}, col {i % COLS})")
        self.assertAlmostEqual(reply.occupancy_threshold, OCC_THRESHOLD, places=6)
        self.assertAlmostEqual(reply.mahalanobis_threshold, MAHALANOBIS_THRESHOLD, places=6)
        self.assertGreaterEqual(len(reply.objects), 1)
        car = max(reply.objects, key=lambda o: o.cell_count)
        self.assertEqual(car.cell_count, 18)
        self.assertAlmostEqual(car.mean_velocity.vx_mps, 6.0, places=4)
        self.assertAlmostEqual(car.heading_velocity_rad, math.atan2(0.2, 6.0), places=4)

    def test_stricter_threshold_changes_labels(self):
        request = inference_pb2.InferenceRequest(grid=make_grid(scene()))
        request.baseline.mahalanobis_threshold = 1000.0
        reply = self.stub.Baseline(request, timeout=10)
        self.assertNotIn(2, set(reply.labels))
        self.assertAlmostEqual(reply.mahalanobis_threshold, 1000.0, places=3)

    def test_invalid_grid_is_rejected_naming_the_field(self):
        cells = scene()
        cells[4][4] = (1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # m(O) > 1
        with self.assertRaises(grpc.RpcError) as ctx:
            self.stub.Baseline(inference_pb2.InferenceRequest(grid=make_grid(cells)), timeout=10)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("occ_mass", ctx.exception.details())

    def test_list_models_and_model_info(self):
        models = self.stub.ListModels(inference_pb2.ListModelsRequest(), timeout=10)
        names = [m.name for m in models.models]
        self.assertIn("nuss_baseline", names)
        baseline = next(m for m in models.models if m.name == "nuss_baseline")
        self.assertIn(inference_pb2.TASK_BASELINE, baseline.tasks)
        info = self.stub.GetModelInfo(inference_pb2.GetModelInfoRequest(name="nuss_baseline"),
                                      timeout=10)
        self.assertEqual(info.name, "nuss_baseline")
        with self.assertRaises(grpc.RpcError) as ctx:
            self.stub.GetModelInfo(inference_pb2.GetModelInfoRequest(name="no_such_model"),
                                   timeout=10)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.NOT_FOUND)


if __name__ == "__main__":
    unittest.main(verbosity=2)
