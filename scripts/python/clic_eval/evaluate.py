"""Absolute pose error (APE) of an estimated trajectory against ground truth: ``scripts/evaluate``.

    scripts/evaluate EST.tum GT.tum [--align se3|sim3|none] [--position-only]
                     [--lever-arm X Y Z] [--max-diff S] [--t-offset S] [--out DIR] [--label NAME]
                     [--plot | --no-plot]

Poses are associated by timestamp (evo's nearest-time association), the estimate is aligned to
the ground truth with Umeyama's method on the positions (se3: rotation + translation; sim3: also
scale; none: as is) and the APE of the translation part is reported (plus the rotation angle
unless --position-only). Importable: ``evaluate()`` returns the metrics as a dict,
``run_evaluation()`` also the aligned trajectories for plotting.
"""

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the clic_eval package importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from evo import EvoException  # noqa: E402
from evo.core import metrics, sync  # noqa: E402
from evo.core.trajectory import PoseTrajectory3D  # noqa: E402

from clic_eval.tum import TumError, read_tum  # noqa: E402

ALIGNMENTS = ("se3", "sim3", "none")
DEFAULT_MAX_DIFF = 0.01  # s
MIN_ASSOCIATED = 3
NTU_VIRAL_PRISM = (-0.2937, -0.0123, -0.2731)  # Leica prism in the NTU VIRAL IMU frame [m]
STATISTICS = ("rmse", "mean", "median", "max", "min", "std")
SUMMARY_STATISTICS = ("rmse", "mean", "median", "max", "std")


class EvaluationError(Exception):
    """The inputs cannot be evaluated (unreadable files, no time overlap, degenerate alignment)."""


@dataclass
class Evaluation:
    """One evaluation: the JSON-able ``result`` and the associated, aligned trajectories."""

    result: dict
    estimate: PoseTrajectory3D
    ground_truth: PoseTrajectory3D
    translation_errors: np.ndarray


def apply_lever_arm(trajectory, lever_arm):
    """Returns a copy of ``trajectory`` whose positions are p + R * lever_arm (same rotations)."""
    lever_arm = np.asarray(lever_arm, dtype=float).reshape(3)
    rotations = np.array([pose[:3, :3] for pose in trajectory.poses_se3])
    positions = trajectory.positions_xyz + rotations @ lever_arm
    return PoseTrajectory3D(positions_xyz=positions,
                            orientations_quat_wxyz=trajectory.orientations_quat_wxyz,
                            timestamps=trajectory.timestamps, name=trajectory.name)


def time_range(trajectory):
    """Returns [first, last] timestamp of a trajectory."""
    return [float(trajectory.timestamps[0]), float(trajectory.timestamps[-1])]


def _describe_range(trajectory):
    """Formats a trajectory's time range for error messages."""
    first, last = time_range(trajectory)
    return f"[{first:.3f}, {last:.3f}] s ({last - first:.1f} s, {trajectory.num_poses} poses)"


def associate(estimate, ground_truth, max_diff=DEFAULT_MAX_DIFF, t_offset=0.0):
    """Associates poses by nearest timestamp (estimate time + t_offset = ground-truth time).

    Returns (ground_truth, estimate) reduced to the matched pairs; raises EvaluationError with
    both time ranges if fewer than MIN_ASSOCIATED pairs are found.
    """
    try:
        gt_sync, est_sync = sync.associate_trajectories(ground_truth, estimate, max_diff=max_diff,
                                                        offset_2=t_offset)
        count = gt_sync.num_poses
    except sync.SyncException:
        count = 0
    if count < MIN_ASSOCIATED:
        raise EvaluationError(
            f"only {count} poses associated (need {MIN_ASSOCIATED}) with max time difference "
            f"{max_diff} s and time offset {t_offset} s; estimate {estimate.name} covers "
            f"{_describe_range(estimate)}, ground truth {ground_truth.name} covers "
            f"{_describe_range(ground_truth)} -- do both use the same clock?")
    return gt_sync, est_sync


def align_trajectory(estimate, ground_truth, method):
    """Aligns ``estimate`` in place to ``ground_truth`` (Umeyama on positions).

    Returns the transform applied: rotation, translation, scale and the method.
    """
    if method not in ALIGNMENTS:
        raise EvaluationError(f"unknown alignment {method!r}, expected one of {ALIGNMENTS}")
    rotation, translation, scale = np.eye(3), np.zeros(3), 1.0
    if method != "none":
        try:
            rotation, translation, scale = estimate.align(ground_truth,
                                                          correct_scale=method == "sim3")
        except EvoException as error:
            raise EvaluationError(f"{method} alignment failed: {error}") from None
    return {"method": method, "rotation": np.asarray(rotation).tolist(),
            "translation": np.asarray(translation).tolist(), "scale": float(scale)}


def ape(ground_truth, estimate, relation):
    """Returns (per-pose errors, statistics dict) of evo's APE for one pose relation."""
    metric = metrics.APE(relation)
    metric.process_data((ground_truth, estimate))
    statistics = {name: float(metric.get_statistic(metrics.StatisticsType(name)))
                  for name in STATISTICS}
    return np.asarray(metric.error), statistics


def _inputs(est_path, gt_path, align_method, position_only, lever_arm, max_diff, t_offset):
    """The evaluation's inputs as recorded in ape.json."""
    return {"estimate": str(Path(est_path).resolve()),
            "ground_truth": str(Path(gt_path).resolve()),
            "align": align_method, "position_only": bool(position_only),
            "lever_arm": None if lever_arm is None else [float(v) for v in lever_arm],
            "max_diff": float(max_diff), "t_offset": float(t_offset)}


def _load(est_path, gt_path, position_only, lever_arm):
    """Reads both files (ground truth positions-only if asked) and applies the lever arm."""
    try:
        ground_truth = read_tum(gt_path, positions_only=position_only)
        estimate = read_tum(est_path, positions_only=position_only and lever_arm is None)
    except TumError as error:
        raise EvaluationError(str(error)) from None
    if lever_arm is not None:
        estimate = apply_lever_arm(estimate, lever_arm)
    return estimate, ground_truth


def run_evaluation(est_path, gt_path, align="se3", position_only=False, lever_arm=None,
                   max_diff=DEFAULT_MAX_DIFF, t_offset=0.0, label=None):
    """Reads, associates, aligns and scores one estimate; returns an Evaluation.

    Args:
        est_path, gt_path: TUM files (estimate: IMU pose in world; ground truth).
        align: "se3" (default), "sim3" or "none".
        position_only: the ground truth has positions only; skip the rotation metrics.
        lever_arm: (x, y, z) in the estimate's body frame; scores p + R * lever_arm.
        max_diff: maximum association time difference [s].
        t_offset: added to the estimate's timestamps before association [s].
        label: name of the estimate in the result and the plot (default: the file stem).
    Raises:
        EvaluationError: with a message for the user.
    """
    if max_diff <= 0:
        raise EvaluationError(f"max_diff must be positive, got {max_diff}")
    estimate, ground_truth = _load(est_path, gt_path, position_only, lever_arm)
    gt_sync, est_sync = associate(estimate, ground_truth, max_diff, t_offset)
    alignment = align_trajectory(est_sync, gt_sync, align)
    errors, translation = ape(gt_sync, est_sync, metrics.PoseRelation.translation_part)
    rotation = None
    if not position_only:
        rotation = ape(gt_sync, est_sync, metrics.PoseRelation.rotation_angle_deg)[1]
    result = {
        "label": label or Path(est_path).stem,
        "inputs": _inputs(est_path, gt_path, align, position_only, lever_arm, max_diff,
                          t_offset),
        "alignment": alignment,
        "counts": {"estimate_poses": estimate.num_poses,
                   "ground_truth_poses": ground_truth.num_poses,
                   "associated": gt_sync.num_poses},
        "time_range": {"estimate": time_range(estimate),
                       "ground_truth": time_range(ground_truth),
                       "associated": time_range(gt_sync)},
        "translation_m": translation,
        "rotation_deg": rotation,
    }
    return Evaluation(result, est_sync, gt_sync, errors)


def evaluate(est_path, gt_path, **options):
    """Returns the metrics dict of ``run_evaluation`` (the content of ape.json)."""
    return run_evaluation(est_path, gt_path, **options).result


def format_summary(result):
    """Returns the human-readable summary: a header, then one line per metric, RMSE first."""
    counts, inputs = result["counts"], result["inputs"]
    lines = [f"APE of {result['label']} against {Path(inputs['ground_truth']).name}: "
             f"{counts['associated']} associated poses "
             f"(of {counts['estimate_poses']} estimated, {counts['ground_truth_poses']} "
             f"ground truth), alignment {inputs['align']}"]
    for name in SUMMARY_STATISTICS:
        lines.append(f"  translation {name:<7} {result['translation_m'][name]:10.4f} m")
    if result["rotation_deg"] is not None:
        lines.append(f"  rotation    {'rmse':<7} {result['rotation_deg']['rmse']:10.4f} deg")
    return "\n".join(lines)


def plot(evaluation, path):
    """Writes the APE figure: top view (x-y) of both trajectories, translation error over time."""
    from matplotlib.figure import Figure  # no pyplot: no display, no global figure state

    result = evaluation.result
    gt_xyz, est_xyz = evaluation.ground_truth.positions_xyz, evaluation.estimate.positions_xyz
    seconds = evaluation.ground_truth.timestamps - evaluation.ground_truth.timestamps[0]
    rmse = result["translation_m"]["rmse"]
    align_method = result["inputs"]["align"]
    figure = Figure(figsize=(13, 5.5), layout="constrained")
    top, error = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.25]})
    top.plot(gt_xyz[:, 0], gt_xyz[:, 1], color="0.25", linewidth=1.6, label="ground truth")
    estimate_label = result["label"]
    if align_method != "none":
        estimate_label += f" ({align_method}-aligned)"
    top.plot(est_xyz[:, 0], est_xyz[:, 1], color="tab:red", linewidth=1.0, label=estimate_label)
    top.plot(gt_xyz[0, 0], gt_xyz[0, 1], "o", color="tab:green", label="start")
    top.set_aspect("equal", adjustable="datalim")
    top.set(xlabel="x [m]", ylabel="y [m]", title="top view")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize="small")
    error.plot(seconds, evaluation.translation_errors, color="tab:blue", linewidth=1.0,
               label="translation error")
    error.axhline(rmse, color="tab:orange", linestyle="--", label=f"RMSE {rmse:.4f} m")
    error.set(xlabel="time since first pose [s]", ylabel="translation error [m]",
              title="translation error over time", xlim=(0, max(seconds[-1], 1e-9)))
    error.set_ylim(bottom=0)
    error.grid(True, alpha=0.3)
    error.legend(loc="upper right", fontsize="small")
    figure.suptitle(f"APE {result['label']}: translation RMSE {rmse:.4f} m "
                    f"({result['counts']['associated']} poses, {align_method} alignment)",
                    fontsize="large")
    figure.savefig(path, dpi=110)


def write_outputs(evaluation, out_dir, with_plot=True):
    """Writes out_dir/ape.json (and out_dir/ape.png); returns the written paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path = out_dir / "ape.json"
    json_path.write_text(json.dumps(evaluation.result, indent=2) + "\n", encoding="utf-8")
    written = [json_path]
    if with_plot:
        png_path = out_dir / "ape.png"
        plot(evaluation, png_path)
        written.append(png_path)
    return written


def parse_args(argv):
    """The command line of scripts/evaluate."""
    parser = argparse.ArgumentParser(
        prog="evaluate",
        description="Absolute pose error (APE) of an estimated trajectory against ground truth.",
        epilog=__doc__.split("\n\n")[2])
    parser.add_argument("estimate", help="estimated trajectory, TUM (t x y z qx qy qz qw)")
    parser.add_argument("ground_truth", help="ground-truth trajectory, TUM")
    parser.add_argument("--align", choices=ALIGNMENTS, default="se3",
                        help="Umeyama alignment of the estimate: se3 (no scale), sim3 (with "
                             "scale), none (default: %(default)s)")
    parser.add_argument("--position-only", action="store_true",
                        help="ground truth has positions only (read t x y z, ignore quaternion "
                             "columns); skip rotation metrics")
    parser.add_argument("--lever-arm", nargs=3, type=float, metavar=("X", "Y", "Z"),
                        help="score the point p + R*(X,Y,Z) of each estimated pose, e.g. the NTU "
                             "VIRAL prism: %s %s %s" % NTU_VIRAL_PRISM)
    parser.add_argument("--max-diff", type=float, default=DEFAULT_MAX_DIFF,
                        help="maximum time difference for associating poses [s] "
                             "(default: %(default)s)")
    parser.add_argument("--t-offset", type=float, default=0.0,
                        help="time offset added to the estimate's timestamps [s] "
                             "(default: %(default)s)")
    parser.add_argument("--out", type=Path, help="write DIR/ape.json and DIR/ape.png")
    parser.add_argument("--label", help="name of the estimate (default: its file stem)")
    parser.add_argument("--plot", action=argparse.BooleanOptionalAction, default=True,
                        help="with --out, also write the plot ape.png (default: on)")
    return parser.parse_args(argv)


def main(argv=None):
    """Entry point of scripts/evaluate; returns the exit code."""
    args = parse_args(argv)
    try:
        evaluation = run_evaluation(args.estimate, args.ground_truth, align=args.align,
                                    position_only=args.position_only, lever_arm=args.lever_arm,
                                    max_diff=args.max_diff, t_offset=args.t_offset,
                                    label=args.label)
    except EvaluationError as error:
        print(f"evaluate: error: {error}", file=sys.stderr)
        return 1
    print(format_summary(evaluation.result))
    if args.out is not None:
        for path in write_outputs(evaluation, args.out, args.plot):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
