"""The time-offset reproductions of issue 22: ``scripts/bench_time_offsets`` (its second part).

    time_offset_matrix.py RUNS.json --out DIR

RUNS.json: {"runs": [{"name", "t_imu_ms", "t_cam_ms", "ground_truth", "calibrated": DIR, "given": DIR,
"zero": DIR}, ...]} with the true offsets in this project's convention (an IMU sample stamped t was
measured at t + t_I on the LiDAR clock, an image at t + t_C), and three clic_offline outputs of the
same bag: with estimator.opt_time_offset ("calibrated"), with the true offsets written in the config
and no calibration ("given") and with neither ("zero", the offsets left at 0). Each output folder
holds a ``time`` file from /usr/bin/time -f "%M %e %U %S" (peak RSS in KB, wall, user, system s).

Per run: the offsets' errors at the end and their largest from 5 s after the estimation starts (on
time_offsets.csv), the failed solves and resets of every output (timing.json), the APE of the three
(evo-equivalent SE(3) alignment, clic_eval.evaluate) and the ratios the issue's criteria name: APE
calibrated / given (<= 1.1), calibrated / zero on the synchronized bags (<= 1.1: the calibration must
not make a run worse), peak RSS calibrated / zero (<= 1.5). Writes DIR/results.md and
DIR/results.json and prints the table with a line per criterion.
"""

import argparse
import json
import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from clic_eval.evaluate import evaluate  # noqa: E402

SETTLE_S = 5.0  # the issue's "within 1 ms from 5 s after the estimation starts"


def read_time(folder):
    """(peak RSS MB, wall s, CPU s) from the `time` file."""
    kb, wall, user, system = Path(folder, "time").read_text().split()[:4]
    return float(kb) / 1024.0, float(wall), float(user) + float(system)


def offsets(folder, t_imu_ms, t_cam_ms):
    data = np.loadtxt(Path(folder) / "time_offsets.csv", delimiter=",", comments="#", ndmin=2)
    t = data[:, 0] - data[0, 0]
    estimated = data[:, 3] > 0.5
    if not estimated.any():
        return None
    start = t[np.argmax(estimated)]
    after = t >= start + SETTLE_S
    out = {"start_s": float(start)}
    for key, col, truth in (("imu", 1, t_imu_ms), ("camera", 2, t_cam_ms)):
        error = data[:, col] * 1e3 - truth
        out[key] = {"final_ms": float(error[-1]),
                    "max_after_ms": float(np.max(np.abs(error[after]))) if after.any() else None}
    return out


def analyse(run):
    r = {"name": run["name"], "t_imu_ms": run["t_imu_ms"], "t_cam_ms": run["t_cam_ms"]}
    for which in ("calibrated", "given", "zero"):
        folder = run[which]
        timing = json.loads((Path(folder) / "timing.json").read_text())
        rss, wall, cpu = read_time(folder)
        r[which] = {"ape_m": evaluate(str(Path(folder) / "trajectory.tum"), run["ground_truth"])["translation_m"]["rmse"],
                    "failed_solves": timing.get("failed_solves", 0), "resets": len(timing.get("resets", [])),
                    "rss_mb": rss, "wall_s": wall, "cpu_s": cpu, "rtf": timing.get("real_time_factor")}
    r["offsets"] = offsets(run["calibrated"], run["t_imu_ms"], run["t_cam_ms"])
    r["ape_vs_given"] = r["calibrated"]["ape_m"] / r["given"]["ape_m"]
    r["ape_vs_zero"] = r["calibrated"]["ape_m"] / r["zero"]["ape_m"]
    r["rss_vs_zero"] = r["calibrated"]["rss_mb"] / r["zero"]["rss_mb"]
    return r


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    runs = json.loads(Path(args.runs).read_text())["runs"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = [analyse(r) for r in runs]
    lines = ["| sequence | truth t_I / t_C (ms) | t_I final / max from +5 s (ms) | t_C final / max from +5 s (ms) | "
             "failed solves, resets (cal / given / zero) | APE calibrated / given / zero (mm) | APE cal/given | "
             "peak RSS cal / zero (MB) | RTF cal / zero |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        o = r["offsets"]
        oi = o["imu"] if o else {"final_ms": None, "max_after_ms": None}
        oc = o["camera"] if o else {"final_ms": None, "max_after_ms": None}
        c, g, z = r["calibrated"], r["given"], r["zero"]
        lines.append(f"| {r['name']} | {r['t_imu_ms']:+.0f} / {r['t_cam_ms']:+.0f} | {fmt(oi['final_ms'], '+.2f')} / "
                     f"{fmt(oi['max_after_ms'], '.2f')} | {fmt(oc['final_ms'], '+.2f')} / {fmt(oc['max_after_ms'], '.2f')} | "
                     f"{c['failed_solves']},{c['resets']} / {g['failed_solves']},{g['resets']} / {z['failed_solves']},{z['resets']} | "
                     f"{c['ape_m'] * 1e3:.2f} / {g['ape_m'] * 1e3:.2f} / {z['ape_m'] * 1e3:.2f} | {r['ape_vs_given']:.2f} | "
                     f"{c['rss_mb']:.0f} / {z['rss_mb']:.0f} | {fmt(c['rtf'], '.2f')} / {fmt(z['rtf'], '.2f')} |")
    offset_runs = [r for r in results if r["offsets"] and (r["t_imu_ms"] != 0 or r["t_cam_ms"] != 0)]
    synchronized = [r for r in results if r["t_imu_ms"] == 0 and r["t_cam_ms"] == 0]

    def worst(values):
        values = [v for v in values if v is not None]
        return max(values) if values else float("nan")

    final = worst([abs(r["offsets"][k]["final_ms"]) for r in offset_runs for k in ("imu", "camera")])
    after = worst([r["offsets"][k]["max_after_ms"] for r in offset_runs for k in ("imu", "camera")])
    failures = sum(r[w]["failed_solves"] + r[w]["resets"] for r in results for w in ("calibrated", "given", "zero"))
    summary = {
        "runs": len(results),
        "worst_final_error_ms": final,
        "worst_error_from_5s_ms": after,
        "failed_solves_and_resets": failures,
        "worst_ape_vs_given": worst([r["ape_vs_given"] for r in results]),
        "worst_ape_vs_zero_synchronized": worst([r["ape_vs_zero"] for r in synchronized]),
        "worst_rss_vs_zero": worst([r["rss_vs_zero"] for r in results]),
    }
    lines += ["",
              f"- offsets within 0.5 ms at the end: worst {final:.3f} ms over {len(offset_runs)} runs",
              f"- offsets within 1 ms from 5 s after the estimation starts: worst {after:.3f} ms",
              f"- failed solves and resets, all {3 * len(results)} runs: {failures}",
              f"- APE calibrated / true offsets given (<= 1.1): worst {summary['worst_ape_vs_given']:.3f}",
              f"- APE calibrated / not calibrated on the synchronized bags (<= 1.1): worst "
              f"{summary['worst_ape_vs_zero_synchronized']:.3f}",
              f"- peak RSS calibrated / not calibrated (<= 1.5): worst {summary['worst_rss_vs_zero']:.3f}"]
    text = "\n".join(lines)
    (out / "results.md").write_text(text + "\n")
    (out / "results.json").write_text(json.dumps({"runs": results, "summary": summary}, indent=2) + "\n")
    print(text)


if __name__ == "__main__":
    main()
