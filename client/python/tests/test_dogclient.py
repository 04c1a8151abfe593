#!/usr/bin/env python3
"""dogclient against a running dogserve.

Environment (set by CTest): DOG_PY_GEN (generated dog.v1 modules), DOGSERVE (binary started here
unless DOGSERVE_ADDRESS names a running server), DOG_MAKE_RECORDING (dog_make_recording).
Checks the plane codecs (FLOAT32/FLOAT16 exact, UINT8 within half a step), Baseline labels for
grids sent in all three dtypes against the Nuss decision computed here with NumPy, the response
decoding (labels, objects), the .dogrec reader, the error for a malformed grid, and balancing
over two servers (calls spread over both; none fails while one of them shuts down gracefully),
and planes and answers through a shared-memory region (the same labels and objects as in band;
refused by a server without shared memory).
"""

import os
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
sys.path.insert(0, os.path.join(_HERE, ".."))
sys.path.insert(0, os.path.join(_HERE, "..", "..", "..", "tests", "e2e"))

import grpc  # noqa: E402

import dog_e2e  # noqa: E402
import dogclient  # noqa: E402
from dog.v1 import grid_pb2  # noqa: E402
from dogclient import recording  # noqa: E402
from dogclient.client import DogClient  # noqa: E402
from dogclient.shared_memory import SharedMemoryRegion  # noqa: E402

ROWS, COLS = 20, 24
F32, F16, U8 = (grid_pb2.PLANE_DTYPE_FLOAT32, grid_pb2.PLANE_DTYPE_FLOAT16,
                grid_pb2.PLANE_DTYPE_UINT8)


def scene():
    """[7, ROWS, COLS]: free background, a fast car, a wall, fast-but-uncertain clutter."""
    g = np.zeros((7, ROWS, COLS), np.float32)
    g[1] = 0.9                     # free
    g[4:6] = 0.1                   # var_vx, var_vy
    g[0, 3:7, 2:9], g[1, 3:7, 2:9] = 0.95, 0.0
    g[2, 3:7, 2:9], g[3, 3:7, 2:9] = 6.0, 0.5          # car: m ~ 19
    g[0, 10:16, 15:17], g[1, 10:16, 15:17] = 0.95, 0.0  # wall: m ~ 0.1
    g[2, 10:16, 15:17] = 0.03
    g[0, 12:15, 3:7], g[1, 12:15, 3:7] = 0.9, 0.0       # clutter: m ~ 0.8
    g[2, 12:15, 3:7], g[4:6, 12:15, 3:7] = 4.0, 25.0
    return g


def nuss_labels(g, occ_threshold=0.7, m_threshold=3.0):
    occ, free, vx, vy, sxx, syy, sxy = (g[i].astype(np.float64) for i in range(7))
    betp = occ + 0.5 * (1.0 - occ - free)
    det = sxx * syy - sxy * sxy
    with np.errstate(divide="ignore", invalid="ignore"):
        m = np.sqrt((syy * vx * vx - 2 * sxy * vx * vy + sxx * vy * vy) / det)
    labels = np.where(betp >= occ_threshold, 1, 0).astype(np.uint8)
    labels[(betp >= occ_threshold) & (m >= m_threshold)] = 2
    return labels


class PlaneCodecTest(unittest.TestCase):
    def test_float_round_trips(self):
        a = np.random.default_rng(1).normal(size=(5, 7)).astype(np.float32)
        np.testing.assert_array_equal(dogclient.plane_to_array(dogclient.plane_from_array(a), 5, 7), a)
        half = dogclient.plane_to_array(dogclient.plane_from_array(a, F16), 5, 7)
        np.testing.assert_array_equal(half, a.astype(np.float16).astype(np.float32))

    def test_uint8_within_half_a_step(self):
        a = np.linspace(-3.0, 5.0, 35, dtype=np.float32).reshape(5, 7)
        plane = dogclient.plane_from_array(a, U8)
        self.assertEqual(len(plane.data), 35)
        self.assertAlmostEqual(plane.offset, -3.0, places=6)
        self.assertAlmostEqual(plane.scale, 8.0 / 255, places=6)
        back = dogclient.plane_to_array(plane, 5, 7)
        self.assertLessEqual(float(np.abs(back - a).max()), plane.scale / 2 + 1e-6)

    def test_errors_name_the_problem(self):
        with self.assertRaisesRegex(ValueError, "2-D"):
            dogclient.plane_from_array(np.zeros(4))
        with self.assertRaisesRegex(ValueError, "plane.data: 8 bytes, expected 24"):
            dogclient.plane_to_array(grid_pb2.Plane(dtype=F32, data=b"\0" * 8), 2, 3)
        with self.assertRaisesRegex(ValueError, "plane.dtype"):
            dogclient.plane_to_array(grid_pb2.Plane(), 1, 1)
        with self.assertRaisesRegex(ValueError, "channels missing: cov_vxy"):
            dogclient.grid_from_arrays({c: np.zeros((2, 2)) for c in dogclient.CHANNELS[:6]})


class ServerTest(unittest.TestCase):
    server = None

    @classmethod
    def setUpClass(cls):
        address = os.environ.get("DOGSERVE_ADDRESS")
        if not address:
            cls.server = dog_e2e.DogServe(dog_e2e.env_path("DOGSERVE")).__enter__()
            address = cls.server.address
        cls.address = address
        cls.client = DogClient(address)
        cls.client.wait_ready(30)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        if cls.server:
            cls.server.__exit__(None, None, None)

    def test_baseline_in_every_dtype(self):
        g = scene()
        for dtype in (F32, F16, U8):
            with self.subTest(dtype=dtype):
                grid = dogclient.grid_from_arrays(g, frame_index=7, dtype=dtype)
                sent = np.stack([dogclient.grid_to_arrays(grid)[c] for c in dogclient.CHANNELS])
                result = self.client.baseline(grid)
                expected = nuss_labels(sent)
                self.assertEqual(int((expected == 2).sum()), 28)  # the car, and nothing else
                np.testing.assert_array_equal(result.labels, expected)
                self.assertIsNone(result.dynamic_probability)
                self.assertEqual(len(result.objects), 1)
                car = result.objects[0]
                self.assertEqual(car.cell_count, 28)
                self.assertAlmostEqual(car.mean_velocity[0], float(sent[2, 4, 4]), places=3)
                self.assertAlmostEqual(car.heading_velocity_rad, np.arctan2(0.5, 6.0), places=2)

    def test_bad_grid_is_invalid_argument(self):
        grid = dogclient.grid_from_arrays(scene())
        grid.vel_x.data = grid.vel_x.data[:-4]
        with self.assertRaises(grpc.RpcError) as ctx:
            self.client.baseline(grid)
        self.assertEqual(ctx.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("vel_x", ctx.exception.details())

    def test_recording_reader_and_baseline_on_it(self):
        with tempfile.TemporaryDirectory(prefix="dogclient_") as tmp:
            path = os.path.join(tmp, "r.dogrec")
            subprocess.run([dog_e2e.env_path("DOG_MAKE_RECORDING"), "--out", path, "--frames",
                            "3", "--rows", "40", "--cols", "48", "--seed", "5"], check=True,
                           capture_output=True, timeout=60)
            rec = recording.read(path)
            example = subprocess.run(
                [sys.executable, os.path.join(_HERE, "..", "examples", "baseline_recording.py"),
                 path, "--server", self.address], capture_output=True, text=True, timeout=60,
                env=dict(os.environ, PYTHONPATH=os.pathsep.join(
                    [os.path.join(_HERE, ".."), os.environ.get("DOG_PY_GEN", "")])))
            self.assertEqual(example.returncode, 0, example.stderr)
            self.assertIn("frame 2:", example.stdout)
            self.assertRegex(example.stdout, r"#1: \d+ cells, [\d.]+ m/s")
        self.assertEqual(len(rec.frames), 3)
        dynamic = 0
        for i, frame in enumerate(rec.frames):
            self.assertEqual(frame.grid.frame_index, i)
            self.assertIsNotNone(frame.truth)
            arrays = dogclient.grid_to_arrays(frame.grid)
            result = self.client.baseline(frame.grid)
            sent = np.stack([arrays[c] for c in dogclient.CHANNELS])
            np.testing.assert_array_equal(result.labels, nuss_labels(sent))
            dynamic += int((result.labels == 2).sum())
        self.assertGreater(dynamic, 0)


def answered(server):
    """OK Baseline requests a server reports on /metrics."""
    total = 0.0
    for line in dog_e2e.http_get(server.metrics_url).splitlines():
        if line.startswith("dog_requests_total{") and 'rpc="Baseline"' in line \
                and 'code="OK"' in line:
            total += float(line.rsplit(None, 1)[1])
    return int(total)


class BalancingTest(unittest.TestCase):
    def test_calls_rotate_over_servers_and_survive_a_graceful_stop(self):
        binary = dog_e2e.env_path("DOGSERVE")
        grid = dogclient.grid_from_arrays(scene(), dtype=U8)
        with dog_e2e.DogServe(binary) as kept, \
                dog_e2e.DogServe(binary, ["--shutdown-grace-s", "1"]) as stopped:
            with DogClient(f"ipv4:{kept.address},{stopped.address}") as client:
                client.wait_ready(30)
                for _ in range(20):
                    client.baseline(grid)
                shares = dog_e2e.wait_until(
                    lambda: (lambda c: c if sum(c) == 20 else None)(
                        [answered(kept), answered(stopped)]), 5, "both servers to count 20 calls")
                # Round robin (the first calls may all go to whichever server connected first).
                self.assertGreaterEqual(min(shares), 6, shares)
                stopper = threading.Thread(target=stopped.stop)
                stopper.start()
                end = time.monotonic() + 1.5  # past the stopped server's grace
                calls = 0
                while time.monotonic() < end:
                    client.baseline(grid)  # raises on any failed call
                    calls += 1
                stopper.join(30)
                self.assertFalse(stopper.is_alive())
                self.assertEqual(stopped.proc.returncode, 0)
                self.assertGreater(answered(kept), shares[0])
                self.assertGreater(calls, 0)


class SharedMemoryTest(unittest.TestCase):
    def test_planes_and_answer_through_shared_memory_equal_the_in_band_answer(self):
        binary = dog_e2e.env_path("DOGSERVE")
        with dog_e2e.DogServe(binary, ["--shared-memory", "true"]) as server, \
                DogClient(server.address) as client:
            client.wait_ready(30)
            grid = dogclient.grid_from_arrays(scene(), frame_index=3, dtype=U8)
            expected = client.baseline(grid)
            with SharedMemoryRegion(client, "pytest", 1 << 20) as region:
                end = region.place_planes(grid, 128)
                self.assertEqual(end, 128 + 7 * ROWS * COLS)
                self.assertEqual(grid.vel_x.data, b"")
                self.assertLess(grid.ByteSize(), 1000)
                response = client.baseline_raw(grid, output_shared_memory=region.ref(end))
                self.assertEqual(response.labels, b"")
                got = region.arrays(response)
                np.testing.assert_array_equal(got.labels, expected.labels)
                np.testing.assert_array_equal(region.labels(response), expected.labels)
                self.assertEqual([o.cell_count for o in got.objects],
                                 [o.cell_count for o in expected.objects])
                with self.assertRaises(ValueError):
                    region.place_planes(dogclient.grid_from_arrays(scene()), (1 << 20) - 10)
        with dog_e2e.DogServe(binary) as server, DogClient(server.address) as client:
            client.wait_ready(30)
            with self.assertRaises(grpc.RpcError) as ctx:
                SharedMemoryRegion(client, "off", 4096)
            self.assertEqual(ctx.exception.code(), grpc.StatusCode.FAILED_PRECONDITION)
            self.assertIn("shared memory is off", ctx.exception.details())


if __name__ == "__main__":
    unittest.main(verbosity=2)
