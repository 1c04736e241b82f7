"""Loop-closure experiment (issue 9, paper Tables IV-VI "w/ loop"): ``scripts/bench_loop``.

    loops.py --out DIR --laps NAME GT OFF_DIR ON_DIR [--laps ...] --streets GT ON_DIR

OFF_DIR / ON_DIR are clic_offline outputs of the same bag without and with loop.enable. Reports
the APE (SE(3)-aligned RMSE) of trajectory.tum without loop closure, and with it of
trajectory.tum (the odometry as it became final, each pose written before later loops) and of
trajectory_loop.tum (the whole trajectory after every correction); the loops closed and refused
(timing.json, loops.csv) with the time each stage of a correction took and the windows the
odometry solved meanwhile. Results go to DIR/results.md and DIR/results.json.
"""

import argparse
import json
import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from clic_eval.evaluate import evaluate  # noqa: E402


def ape(path, gt):
    return evaluate(str(path), str(gt))["translation_m"]["rmse"]


def loop_stats(run_dir):
    timing = json.loads((Path(run_dir) / "timing.json").read_text())
    loops = timing.get("loops", {"closed": 0, "candidates": 0, "refused": 0, "within_noise": 0})
    rows = []
    csv = Path(run_dir) / "loops.csv"
    if csv.exists():
        data = np.loadtxt(csv, delimiter=",", comments="#", ndmin=2)
        if data.size:
            rows = data
    out = dict(loops)
    if len(rows):
        col = {"correction_m": 11, "icp_s": 13, "graph_s": 14, "spline_s": 15, "apply_s": 16, "wall_s": 17,
               "windows_meanwhile": 18}
        for name, c in col.items():
            out[name + "_median"] = float(np.median(rows[:, c]))
            out[name + "_max"] = float(np.max(rows[:, c]))
        out["first_correction_m"] = float(rows[0, 11])
        out["first_match_gap_s"] = float(rows[0, 1] - rows[0, 2])
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--laps", nargs=4, metavar=("NAME", "GT", "OFF", "ON"), action="append", required=True)
    p.add_argument("--streets", nargs=2, metavar=("GT", "ON"), required=True)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {"laps": {}, "streets": {"ape_on_odometry_m": ape(Path(args.streets[1]) / "trajectory.tum", args.streets[0]),
                                   "loops": loop_stats(args.streets[1])}}
    for name, gt, off, on in args.laps:
        L = {"ape_off_m": ape(Path(off) / "trajectory.tum", gt),
             "ape_on_odometry_m": ape(Path(on) / "trajectory.tum", gt),
             "ape_on_corrected_m": ape(Path(on) / "trajectory_loop.tum", gt),
             "loops": loop_stats(on)}
        L["ratio_corrected"] = L["ape_on_corrected_m"] / L["ape_off_m"]
        L["ratio_odometry"] = L["ape_on_odometry_m"] / L["ape_off_m"]
        res["laps"][name] = L
    lines = [
        "| sequence | loop closure | APE trajectory.tum (m) | APE trajectory_loop.tum (m) | loops closed / candidates |",
        "|---|---|---|---|---|",
    ]
    for name, L in res["laps"].items():
        lo = L["loops"]
        lines += [
            f"| {name} | off | {L['ape_off_m']:.4f} | - | - |",
            f"| {name} | on | {L['ape_on_odometry_m']:.4f} ({L['ratio_odometry']:.2f}x) | "
            f"{L['ape_on_corrected_m']:.4f} ({L['ratio_corrected']:.2f}x) | {lo['closed']} / {lo['candidates']} "
            f"({lo.get('within_noise', 0)} within the ICP's noise, {lo['refused']} refused) |",
        ]
    so = res["streets"]["loops"]
    lines += [
        f"| streets hairpin (never revisited) | on, radius 15 m | {res['streets']['ape_on_odometry_m']:.4f} | - | "
        f"{so['closed']} / {so['candidates']} ({so['refused']} refused) |",
        "",
    ]
    lo = next(iter(res["laps"].values()))["loops"]
    if "icp_s_median" in lo:
        lines.append(
            f"Per correction (median / max): ICP {lo['icp_s_median']:.3f} / {lo['icp_s_max']:.3f} s, pose graph "
            f"{lo['graph_s_median']:.3f} / {lo['graph_s_max']:.3f} s, spline {lo['spline_s_median']:.3f} / "
            f"{lo['spline_s_max']:.3f} s on the loop thread; applied in {lo['apply_s_median']:.3f} / "
            f"{lo['apply_s_max']:.3f} s on the estimator's; {lo['wall_s_median']:.2f} / {lo['wall_s_max']:.2f} s from "
            f"the start of the verification to the correction, {lo['windows_meanwhile_median']:.0f} / "
            f"{lo['windows_meanwhile_max']:.0f} windows solved meanwhile. First loop: "
            f"{lo['first_correction_m']:.3f} m corrected, {lo['first_match_gap_s']:.1f} s after its match.")
    text = "\n".join(lines)
    (out / "results.md").write_text(text + "\n")
    (out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    print(text)


if __name__ == "__main__":
    main()
