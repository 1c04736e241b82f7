"""Tests of scripts/evaluate (clic_eval.evaluate) on a synthetic helix with known errors."""

import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np
from evo.core.trajectory import PoseTrajectory3D
from evo.tools import file_interface
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts" / "python"))

from clic_eval import evaluate as ev  # noqa: E402
from clic_eval.tum import write_tum  # noqa: E402

T0 = 1_600_000_000.123  # a realistic bag clock
RATE = 100.0  # Hz
DURATION = 30.0  # s
PRISM = np.array(ev.NTU_VIRAL_PRISM)
# The known rigid transform between the estimate's world and the ground truth's world.
WORLD_ROTATION = Rotation.from_euler("zyx", [35.0, -8.0, 5.0], degrees=True)
WORLD_TRANSLATION = np.array([4.0, -3.0, 1.5])


def helix():
    """Ground truth: stamps, positions (n, 3), rotations of a 30 s helix with wobbling attitude."""
    seconds = np.arange(0.0, DURATION, 1.0 / RATE)
    omega = 2.0 * np.pi / 15.0
    positions = np.column_stack([10.0 * np.cos(omega * seconds), 10.0 * np.sin(omega * seconds),
                                 0.4 * seconds + 0.3 * np.sin(1.3 * seconds)])
    euler = np.column_stack([omega * seconds + np.pi / 2, 0.1 * np.sin(0.7 * seconds),
                             0.15 * np.sin(1.1 * seconds)])
    return T0 + seconds, positions, Rotation.from_euler("zyx", euler)


def perturbation(positions):
    """A small deterministic position error orthogonal to what an SE(3) alignment can absorb.

    Zero mean and uncorrelated with the centred positions, so Umeyama's optimum is the exact
    inverse of the world transform and the aligned RMSE is exactly this perturbation's RMSE.
    """
    index = np.arange(len(positions))
    raw = 0.03 * np.column_stack([np.sin(0.37 * index), np.cos(0.23 * index + 1.0),
                                  np.sin(0.11 * index + 2.0)])
    design = np.column_stack([np.ones(len(positions)), positions - positions.mean(axis=0)])
    coefficients, *_ = np.linalg.lstsq(design, raw, rcond=None)
    return raw - design @ coefficients


def to_estimate_world(positions, rotations):
    """Maps poses into the estimate's world frame by the known rigid transform."""
    return WORLD_ROTATION.apply(positions) + WORLD_TRANSLATION, WORLD_ROTATION * rotations


def write_evo_tum(path, stamps, positions, rotations):
    """Writes a TUM file with evo's own writer (so the reader is checked against evo's format)."""
    quat_wxyz = np.roll(rotations.as_quat(), 1, axis=1)
    trajectory = PoseTrajectory3D(positions_xyz=positions, orientations_quat_wxyz=quat_wxyz,
                                  timestamps=stamps)
    file_interface.write_tum_trajectory_file(str(path), trajectory)


class EvaluateTest(unittest.TestCase):
    """APE against a helix: alignment, position-only, lever arm, errors, the CLI."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="clic_evaluate_test_")
        cls.dir = Path(cls.tmp.name)
        stamps, positions, rotations = helix()
        cls.delta = perturbation(positions)
        cls.delta_rmse = float(np.sqrt(np.mean(np.sum(cls.delta ** 2, axis=1))))
        cls.gt = cls.dir / "gt.tum"
        write_evo_tum(cls.gt, stamps, positions, rotations)
        est_positions, est_rotations = to_estimate_world(positions + cls.delta, rotations)
        cls.est = cls.dir / "est.tum"  # stamps jittered by 2 ms: within the default max_diff
        write_evo_tum(cls.est, stamps + 0.002, est_positions, est_rotations)
        cls.stamps, cls.positions, cls.rotations = stamps, positions, rotations
        cls.result = ev.evaluate(cls.est, cls.gt)  # the default evaluation, shared by tests

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def write(self, name, text):
        """Writes a file into the temporary folder and returns its path."""
        path = self.dir / name
        path.write_text(text)
        return path

    def test_se3_alignment_leaves_exactly_the_perturbation(self):
        result = self.result
        self.assertGreater(self.delta_rmse, 0.01)
        self.assertAlmostEqual(result["translation_m"]["rmse"], self.delta_rmse, delta=1e-6)
        self.assertEqual(result["counts"]["associated"], len(self.stamps))
        self.assertEqual(result["alignment"]["method"], "se3")
        self.assertAlmostEqual(result["alignment"]["scale"], 1.0)
        self.assertLess(result["rotation_deg"]["rmse"], 1e-4)
        for name in ("mean", "median", "max", "std"):
            self.assertIn(name, result["translation_m"])

    def test_alignment_matrix_is_the_inverse_world_transform(self):
        expected = WORLD_ROTATION.inv().as_matrix()
        np.testing.assert_allclose(self.result["alignment"]["rotation"], expected, atol=1e-7)

    def test_no_alignment_gives_a_large_error(self):
        result = ev.evaluate(self.est, self.gt, align="none")
        self.assertGreater(result["translation_m"]["rmse"], 1.0)
        self.assertGreater(result["rotation_deg"]["rmse"], 10.0)

    def test_sim3_recovers_a_scaled_estimate(self):
        stamps, positions, rotations = self.stamps, self.positions, self.rotations
        est_positions, est_rotations = to_estimate_world(positions + self.delta, rotations)
        scaled = self.dir / "scaled.tum"
        write_evo_tum(scaled, stamps, 1.7 * est_positions, est_rotations)
        sim3 = ev.evaluate(scaled, self.gt, align="sim3", position_only=True)
        self.assertAlmostEqual(sim3["alignment"]["scale"], 1.0 / 1.7, delta=1e-4)
        self.assertAlmostEqual(sim3["translation_m"]["rmse"], self.delta_rmse, delta=1e-3)
        se3 = ev.evaluate(scaled, self.gt, position_only=True)
        self.assertGreater(se3["translation_m"]["rmse"], 1.0)

    def test_position_only_ignores_garbage_quaternions(self):
        lines = ["# prism positions; quaternion columns are garbage or missing"]
        for i, (stamp, p) in enumerate(zip(self.stamps, self.positions)):
            garbage = ("", " 0 0 0 0", " nan x -- 7", " 1 2 3 4 5 6")[i % 4]
            lines.append(f"{stamp:.6f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f}{garbage}")
        gt = self.write("prism_garbage.tum", "\n".join(lines) + "\n")
        result = ev.evaluate(self.est, gt, position_only=True)
        self.assertAlmostEqual(result["translation_m"]["rmse"], self.delta_rmse, delta=1e-6)
        self.assertIsNone(result["rotation_deg"])
        expected = r"prism_garbage\.tum:2: expected at least 8"
        with self.assertRaisesRegex(ev.EvaluationError, expected):
            ev.evaluate(self.est, gt)  # without --position-only the garbage is an error

    def test_lever_arm_maps_imu_poses_to_the_prism(self):
        # The ground truth tracks the prism; the estimate is the IMU pose p - R*l, in its own world.
        imu_positions = self.positions - self.rotations.apply(PRISM)
        est_positions, est_rotations = to_estimate_world(imu_positions, self.rotations)
        est = self.dir / "imu.tum"
        write_evo_tum(est, self.stamps, est_positions, est_rotations)
        prism = self.dir / "prism.tum"
        write_tum(prism, self.stamps, self.positions)
        with_arm = ev.evaluate(est, prism, position_only=True, lever_arm=PRISM)
        self.assertLess(with_arm["translation_m"]["rmse"], 1e-6)
        without = ev.evaluate(est, prism, position_only=True)
        self.assertGreater(without["translation_m"]["rmse"], 0.01)

    def test_disjoint_time_ranges_name_both_ranges(self):
        stamps, positions, rotations = self.stamps, self.positions, self.rotations
        late = self.dir / "late.tum"
        write_evo_tum(late, stamps + 1000.0, positions, rotations)
        with self.assertRaises(ev.EvaluationError) as caught:
            ev.evaluate(late, self.gt)
        message = str(caught.exception)
        self.assertIn("only 0 poses associated", message)
        self.assertIn(f"[{T0 + 1000.0:.3f}, ", message)  # the estimate's range
        self.assertIn(f"[{T0:.3f}, ", message)  # the ground truth's range
        # The fix the message hints at: an offset between the clocks.
        shifted = ev.evaluate(late, self.gt, t_offset=-1000.0, position_only=True)
        self.assertAlmostEqual(shifted["translation_m"]["rmse"], 0.0, delta=1e-6)

    def test_fewer_than_three_associated_poses_fail(self):
        two = self.write("two.tum", "".join(f"{T0 + i * 0.01:.6f} 0 0 0 0 0 0 1\n"
                                            for i in range(2)))
        with self.assertRaisesRegex(ev.EvaluationError, "only 2 poses associated"):
            ev.evaluate(self.est, two)

    def test_unreadable_line_names_file_and_line(self):
        bad = self.write("bad.tum", "# header\n1.6e9 0 0 0 0 0 0 1\n\n1.6e9 1 x 0 0 0 0 1\n")
        with self.assertRaisesRegex(ev.EvaluationError, r"bad\.tum:4: not a number"):
            ev.evaluate(bad, self.gt)

    def test_empty_file_fails(self):
        empty = self.write("empty.tum", "# nothing but a comment\n\n")
        with self.assertRaisesRegex(ev.EvaluationError, "empty file"):
            ev.evaluate(self.est, empty)

    def test_summary_lists_rmse_first_with_units(self):
        summary = ev.format_summary(self.result).splitlines()
        self.assertRegex(summary[1], r"translation rmse\s+\d+\.\d+ m$")
        self.assertTrue(any(line.strip().startswith("rotation") and line.endswith(" deg")
                            for line in summary))

    def run_cli(self, *args):
        """Runs scripts/evaluate; returns the CompletedProcess."""
        return subprocess.run([str(REPO / "scripts" / "evaluate"), *map(str, args)],
                              capture_output=True, text=True, timeout=120, check=False)

    def test_cli_writes_json_and_plot(self):
        out = self.dir / "cli_out"
        process = self.run_cli(self.est, self.gt, "--out", out, "--label", "helix")
        self.assertEqual(process.returncode, 0, process.stderr)
        self.assertIn("translation rmse", process.stdout)
        result = json.loads((out / "ape.json").read_text())
        self.assertEqual(result["label"], "helix")
        self.assertAlmostEqual(result["translation_m"]["rmse"], self.delta_rmse, delta=1e-6)
        self.assertEqual(result["inputs"]["align"], "se3")
        png = (out / "ape.png").read_bytes()
        self.assertTrue(png.startswith(b"\x89PNG"))
        self.assertGreater(len(png), 10_000)

    def test_cli_missing_file_fails_clearly(self):
        missing = self.dir / "does_not_exist.tum"
        process = self.run_cli(self.est, missing)
        self.assertNotEqual(process.returncode, 0)
        self.assertIn(f"{missing}: no such file", process.stderr)


if __name__ == "__main__":
    unittest.main()
