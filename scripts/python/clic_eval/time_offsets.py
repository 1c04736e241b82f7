"""Online temporal calibration experiment (paper Fig. 11): ``scripts/bench_time_offsets``.

    time_offsets.py RUNS.json --out DIR

RUNS.json lists the runs: {"runs": [{"name", "imu_offset", "camera_offset", "ground_truth",
"calibrated": DIR, "uncalibrated": DIR}, ...]} where the offsets are the simulator's injected clock
offsets (stamps = true time + offset), so the true t_I and t_C are their negatives; "calibrated" is
a clic_offline output with estimator.opt_time_offset on (its time_offsets.csv), "uncalibrated" the
same bag with it off. For t_I and t_C of every run it reports: the error when the estimation
starts, the time from then until the error first drops below 1 ms and until it stays there, the
error 3 s after the start and at the end, when the run started again with the settled offsets
(estimator.time_offset_rerun; timing.json), and the APE of both runs, also relative to the
calibrated run of the synchronized bag (offset 0) if there is one; then the mean and standard
deviation of the final errors, and plots the errors over time to DIR/time_offsets.png. Results
also go to DIR/results.json and DIR/results.md.
"""

import argparse
import json
import sys
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from clic_eval.evaluate import evaluate  # noqa: E402

CONVERGED_S = 1e-3  # |error| below this from some time on: converged
WITHIN_S = 3.0      # the issue's "within 3 s of enabling"


def read_offsets(path):
    """time_offsets.csv -> (t, t_I, t_C, estimated) arrays."""
    data = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    return data[:, 0], data[:, 1], data[:, 2], data[:, 3] > 0.5


def convergence(t, error, t_start):
    """Seconds from t_start until |error| stays below CONVERGED_S (None: never)."""
    bad = np.nonzero(np.abs(error) >= CONVERGED_S)[0]
    if len(bad) == 0:
        return 0.0
    if bad[-1] + 1 >= len(t):
        return None
    return max(0.0, float(t[bad[-1] + 1] - t_start))


def first_below(t, error, t_start):
    """Seconds from t_start until |error| first drops below CONVERGED_S (None: never)."""
    good = np.nonzero(np.abs(error) < CONVERGED_S)[0]
    return None if len(good) == 0 else max(0.0, float(t[good[0]] - t_start))


def analyse(run):
    t, t_imu, t_cam, estimated = read_offsets(Path(run["calibrated"]) / "time_offsets.csv")
    if not estimated.any():
        raise SystemExit(f"{run['name']}: the offsets were never estimated (run shorter than the delay?)")
    start = int(np.argmax(estimated))
    t_start = float(t[start - 1]) if start > 0 else float(t[0])
    out = {"name": run["name"], "t_start": t_start - float(t[0]), "series": {}}
    for key, values, truth in (("imu", t_imu, -run["imu_offset"]), ("camera", t_cam, -run["camera_offset"])):
        error = values - truth
        after = t >= t_start
        at3 = np.nonzero(t >= t_start + WITHIN_S)[0]
        out[key] = {
            "truth_ms": truth * 1e3,
            "start_error_ms": float(error[max(0, start - 1)]) * 1e3,  # the start value's
            "converged_after_s": convergence(t[after], error[after], t_start),
            "first_below_after_s": first_below(t[after], error[after], t_start),
            "error_at_3s_ms": float(error[at3[0]]) * 1e3 if len(at3) else None,
            "final_error_ms": float(error[-1]) * 1e3,
        }
        out["series"][key] = ((t - t[0]).tolist(), (error * 1e3).tolist())
    timing = json.loads((Path(run["calibrated"]) / "timing.json").read_text())
    restart = timing.get("time_offset_restart")
    out["restart_s"] = restart["data_s"] if restart else None
    for which in ("calibrated", "uncalibrated"):
        if run.get(which):
            result = evaluate(str(Path(run[which]) / "trajectory.tum"), run["ground_truth"])
            out[f"ape_{which}_m"] = result["translation_m"]["rmse"]
    return out


def plot(results, path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 7))
    for row, key, title in ((0, "imu", "IMU time offset t_I"), (1, "camera", "camera time offset t_C")):
        ax = fig.add_subplot(2, 1, row + 1)
        for r in results:
            t, e = r["series"][key]
            t, e = np.asarray(t), np.asarray(e)
            keep = t >= r["t_start"] - 1.0
            line = ax.plot(t[keep], e[keep], label=f"{r[key]['truth_ms']:+.0f} ms")[0]
            if r["restart_s"] is not None:
                ax.axvline(r["restart_s"], color=line.get_color(), lw=0.8, ls=":")
        ax.axhline(1.0, color="0.6", lw=0.8, ls="--")
        ax.axhline(-1.0, color="0.6", lw=0.8, ls="--")
        ax.set_ylim(-25, 25)
        ax.set_ylabel("error (ms)")
        ax.set_title(f"{title}: estimate - truth, from the start of the estimation (dotted: settled, a second run starts; s of data)")
        ax.grid(True, lw=0.3)
        ax.legend(title="truth", fontsize=8, ncol=5)
    fig.axes[-1].set_xlabel("time since the start of the sequence (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def fmt(x, spec=".2f", none="never"):
    return none if x is None else format(x, spec)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    runs = json.loads(Path(args.runs).read_text())["runs"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = [analyse(r) for r in runs]
    plot(results, out / "time_offsets.png")
    synchronized = [r for r, run in zip(results, runs) if run["imu_offset"] == 0 and run["camera_offset"] == 0]
    reference = synchronized[0].get("ape_calibrated_m") if synchronized else None
    for r in results:
        for which in ("calibrated", "uncalibrated"):
            ape = r.get(f"ape_{which}_m")
            r[f"ape_{which}_vs_synchronized"] = ape / reference if ape is not None and reference else None
    lines = ["| run | offset | truth (ms) | error at start (ms) | first < 1 ms after (s) | < 1 ms from then on after (s) | "
             "error +3 s (ms) | final error (ms) | restart at (s of data) | APE calibrated (m; x synchronized) | "
             "APE uncalibrated (m; x synchronized) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = {}
    for key in ("imu", "camera"):
        finals = [r[key]["final_error_ms"] for r in results]
        conv = [r[key]["converged_after_s"] for r in results]
        first = [r[key]["first_below_after_s"] for r in results]
        summary[key] = {"final_error_mean_ms": float(np.mean(finals)), "final_error_std_ms": float(np.std(finals)),
                        "max_abs_final_error_ms": float(np.max(np.abs(finals))),
                        "max_converged_after_s": None if None in conv else float(np.max(conv)),
                        "max_first_below_after_s": None if None in first else float(np.max(first))}
        for r in results:
            s = r[key]
            lines.append(f"| {r['name']} | {key} | {s['truth_ms']:+.1f} | {fmt(s['start_error_ms'])} | "
                         f"{fmt(s['first_below_after_s'], '.1f')} | {fmt(s['converged_after_s'], '.1f')} | "
                         f"{fmt(s['error_at_3s_ms'])} | "
                         f"{s['final_error_ms']:+.3f} | {fmt(r['restart_s'], '.1f', 'no')} | "
                         f"{fmt(r.get('ape_calibrated_m'), '.4f')}; {fmt(r['ape_calibrated_vs_synchronized'], '.2f', '-')} | "
                         f"{fmt(r.get('ape_uncalibrated_m'), '.4f')}; {fmt(r['ape_uncalibrated_vs_synchronized'], '.2f', '-')} |")
    lines.append("")
    for key, s in summary.items():
        lines.append(f"{key}: final error mean {s['final_error_mean_ms']:+.3f} ms, std {s['final_error_std_ms']:.3f} ms, "
                     f"max |final| {s['max_abs_final_error_ms']:.3f} ms; below 1 ms first at most "
                     f"{fmt(s['max_first_below_after_s'], '.1f')} s, and from then on at most "
                     f"{fmt(s['max_converged_after_s'], '.1f')} s after the start of the estimation")
    text = "\n".join(lines)
    (out / "results.md").write_text(text + "\n")
    for r in results:
        del r["series"]
    (out / "results.json").write_text(json.dumps({"runs": results, "summary": summary}, indent=2) + "\n")
    print(text)
    print(f"plot: {out / 'time_offsets.png'}")


if __name__ == "__main__":
    main()
