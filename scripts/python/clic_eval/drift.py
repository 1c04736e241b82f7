"""End drift of an estimated trajectory: its first pose aligned to the ground truth's at that time,
how far its last pose is from the truth's, and that as a share of the path the truth travelled
between them (the figure of issue 24's table: "end drift with the first pose aligned")."""

import argparse
import json
import sys

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from clic_eval.tum import TumError, read_tum


def _truth_at(gt, stamps):
    """Ground-truth positions (linear) and rotations (slerp) at ``stamps`` within its span."""
    positions = np.column_stack([np.interp(stamps, gt.timestamps, gt.positions_xyz[:, k]) for k in range(3)])
    rotations = Slerp(gt.timestamps, Rotation.from_quat(gt.orientations_quat_wxyz[:, [1, 2, 3, 0]]))(stamps)
    return positions, rotations


def end_drift(est, gt):
    """Returns {"path_m", "end_drift_m", "end_drift_percent", "duration_s"} for two evo
    trajectories; the estimate is cut to the ground truth's time span."""
    inside = (est.timestamps >= gt.timestamps[0]) & (est.timestamps <= gt.timestamps[-1])
    if inside.sum() < 2:
        raise ValueError("the estimate and the ground truth share fewer than two stamps")
    stamps = est.timestamps[inside]
    p_est = est.positions_xyz[inside]
    r_est = Rotation.from_quat(est.orientations_quat_wxyz[inside][:, [1, 2, 3, 0]])
    p_gt, r_gt = _truth_at(gt, stamps[[0, -1]])
    r_align = r_gt[0] * r_est[0].inv()
    t_align = p_gt[0] - r_align.apply(p_est[0])
    drift = float(np.linalg.norm(r_align.apply(p_est[-1]) + t_align - p_gt[1]))
    span = (gt.timestamps >= stamps[0]) & (gt.timestamps <= stamps[-1])
    path_points = np.vstack([p_gt[0], gt.positions_xyz[span], p_gt[1]])
    path = float(np.sum(np.linalg.norm(np.diff(path_points, axis=0), axis=1)))
    return {"path_m": path, "end_drift_m": drift, "end_drift_percent": 100.0 * drift / path if path > 0 else float("nan"),
            "duration_s": float(stamps[-1] - stamps[0])}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("estimate")
    parser.add_argument("ground_truth")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    try:
        figures = end_drift(read_tum(args.estimate), read_tum(args.ground_truth))
    except (TumError, ValueError) as error:
        print(f"drift: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(figures))
    else:
        print(f"end drift {figures['end_drift_m']:.3f} m over {figures['path_m']:.1f} m "
              f"({figures['end_drift_percent']:.2f} %) in {figures['duration_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
