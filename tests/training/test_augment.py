import math
import unittest

import numpy as np

from dogtrain import augment
from dogtrain import channels as ch


def empty_frame(rows, cols):
    planes = np.zeros((ch.NUM_CHANNELS, rows, cols), np.float32)
    planes[ch.FREE_MASS] = 0.9
    return planes


class RotationTest(unittest.TestCase):
    def test_known_cell_lands_where_it_should(self):
        # 9x9 grid, centre (4, 4). A cell 3 columns right of the centre (world +x) rotated by
        # +90 degrees (CCW) must land 3 cells above the centre (world +y = smaller row).
        planes = empty_frame(9, 9)
        planes[ch.OCC_MASS, 4, 7] = 0.95
        planes[ch.FREE_MASS, 4, 7] = 0.0
        out, _, _ = augment.rotate_frame(planes, angle=math.pi / 2)
        self.assertAlmostEqual(float(out[ch.OCC_MASS, 1, 4]), 0.95, places=6)
        self.assertEqual(float(out[ch.OCC_MASS, 4, 7]), 0.0)

    def test_velocity_rotates_with_the_grid(self):
        planes = empty_frame(9, 9)
        planes[ch.VEL_X, 4, 4] = 5.0  # moving along +x
        out, _, _ = augment.rotate_frame(planes, angle=math.pi / 2)
        self.assertAlmostEqual(float(out[ch.VEL_X, 4, 4]), 0.0, places=5)
        self.assertAlmostEqual(float(out[ch.VEL_Y, 4, 4]), 5.0, places=5)
        out, _, _ = augment.rotate_frame(planes, angle=math.radians(30))
        self.assertAlmostEqual(float(out[ch.VEL_X, 4, 4]), 5 * math.cos(math.radians(30)), 4)
        self.assertAlmostEqual(float(out[ch.VEL_Y, 4, 4]), 5 * math.sin(math.radians(30)), 4)

    def test_covariance_rotates_as_r_s_rt(self):
        planes = empty_frame(5, 5)
        planes[ch.VAR_VX, 2, 2], planes[ch.VAR_VY, 2, 2], planes[ch.COV_VXY, 2, 2] = 4.0, 1.0, 0.5
        angle = math.radians(40)
        out, _, _ = augment.rotate_frame(planes, angle=angle)
        r = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        expected = r @ np.array([[4.0, 0.5], [0.5, 1.0]]) @ r.T
        got = np.array([[out[ch.VAR_VX, 2, 2], out[ch.COV_VXY, 2, 2]],
                        [out[ch.COV_VXY, 2, 2], out[ch.VAR_VY, 2, 2]]])
        np.testing.assert_allclose(got, expected, atol=1e-5)

    def test_corners_are_unknown_and_still(self):
        planes = empty_frame(21, 21)
        planes[ch.VEL_X] = 3.0
        out, labels, _ = augment.rotate_frame(planes, np.ones((21, 21), np.uint8),
                                              angle=math.radians(45))
        # The top-left corner's source lies outside the grid at 45 degrees.
        self.assertEqual(float(out[ch.OCC_MASS, 0, 0]), 0.0)
        self.assertEqual(float(out[ch.FREE_MASS, 0, 0]), 0.0)  # m(O)=m(F)=0: P(O) = 0.5
        self.assertEqual(float(out[ch.VEL_X, 0, 0]), 0.0)
        self.assertEqual(int(labels[0, 0]), ch.FREE_OR_UNKNOWN)
        self.assertEqual(int(labels[10, 10]), 1)

    def test_heading_follows_rotation_on_dynamic_cells(self):
        planes = empty_frame(7, 7)
        labels = np.zeros((7, 7), np.uint8)
        labels[3, 3] = ch.DYNAMIC
        heading = np.zeros((7, 7), np.float32)
        heading[3, 3] = math.radians(170)
        _, _, out = augment.rotate_frame(planes, labels, heading, angle=math.radians(20))
        self.assertAlmostEqual(float(out[3, 3]), math.radians(-170), places=5)

    def test_identity_and_full_turn(self):
        rng = np.random.default_rng(1)
        planes = rng.random((ch.NUM_CHANNELS, 12, 12)).astype(np.float32)
        out, _, _ = augment.rotate_frame(planes, angle=0.0)
        np.testing.assert_allclose(out, planes, atol=1e-6)
        self.assertEqual(len(augment.rotation_angles()), 36)


if __name__ == "__main__":
    unittest.main()
