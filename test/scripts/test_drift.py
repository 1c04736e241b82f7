"""Tests of clic_eval.drift (the end drift with the first pose aligned) on synthetic trajectories."""

import sys
import unittest
from pathlib import Path

import numpy as np
from evo.core.trajectory import PoseTrajectory3D
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts" / "python"))

from clic_eval.drift import end_drift  # noqa: E402


def trajectory(stamps, positions, rotations):
    quat_xyzw = rotations.as_quat()
    return PoseTrajectory3D(positions_xyz=positions, orientations_quat_wxyz=quat_xyzw[:, [3, 0, 1, 2]],
                            timestamps=stamps)


class EndDriftTest(unittest.TestCase):
    def setUp(self):
        self.t = 1_600_000_000.0 + np.arange(0.0, 20.0, 0.01)
        s = 5.0 * (self.t - self.t[0])  # 5 m/s along x: 99.95 m
        self.p = np.column_stack([s, np.zeros_like(s), np.full_like(s, 0.8)])
        self.r = Rotation.from_euler("z", np.zeros_like(s))
        self.gt = trajectory(self.t, self.p, self.r)

    def test_an_estimate_in_another_world_frame_with_a_growing_error_along_the_axis(self):
        # The estimate's world: rotated 30 degrees in yaw and shifted; its error 0.5 m at the end.
        world = Rotation.from_euler("z", 30.0, degrees=True)
        err = np.column_stack([0.5 * ((self.t - self.t[0]) / 19.99) ** 2, np.zeros_like(self.t), np.zeros_like(self.t)])
        est = trajectory(self.t, world.apply(self.p + err) + np.array([3.0, -2.0, 1.0]), world * self.r)
        figures = end_drift(est, self.gt)
        self.assertAlmostEqual(figures["path_m"], 99.95, places=6)
        self.assertAlmostEqual(figures["end_drift_m"], 0.5, places=6)
        self.assertAlmostEqual(figures["end_drift_percent"], 0.5 / 99.95 * 100.0, places=6)

    def test_the_first_poses_rotation_is_part_of_the_alignment(self):
        # The whole estimate turned 0.01 rad about its first position: the first pose's alignment
        # (its rotation included) takes that out, so there is no drift; a position-only alignment
        # would report 100 m * 0.01 = 1 m.
        yaw = Rotation.from_euler("z", 0.01)
        est = trajectory(self.t, yaw.apply(self.p - self.p[0]) + self.p[0], yaw * self.r)
        figures = end_drift(est, self.gt)
        self.assertAlmostEqual(figures["end_drift_m"], 0.0, places=6)

    def test_no_common_time_is_an_error(self):
        est = trajectory(self.t + 100.0, self.p, self.r)
        with self.assertRaises(ValueError):
            end_drift(est, self.gt)


if __name__ == "__main__":
    unittest.main()
