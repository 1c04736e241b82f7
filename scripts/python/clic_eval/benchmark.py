"""Runs the estimator on (bag, config) pairs, evaluates each, prints one table: scripts/benchmark.

    scripts/benchmark RUNS.yaml [--out DIR] [--runner TEMPLATE] [--only NAME ...] [--skip-existing]

Each run gets DIR/<name>/ as the runner's {out}; the runner's output goes to DIR/<name>/run.log and
it is expected to write trajectory.tum, timing.json and config_used.yaml there. The benchmark
measures the runner's wall time and peak RSS, scores trajectory.tum with clic_eval.evaluate
(DIR/<name>/ape.json, ape.png) and writes DIR/results.md and DIR/results.json. Its exit code is
1 if any run failed, 2 for a bad RUNS.yaml or command line.
"""

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the clic_eval package importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml  # noqa: E402

from clic_eval import evaluate as ev  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[3]
DEFAULT_RUNNER = "rosrun clic clic_offline --config {config} --bag {bag} --out {out}"
PLACEHOLDERS = ("config", "bag", "out", "name")
RUN_KEYS = {"name", "bag", "config", "ground_truth", "setup", "position_only", "lever_arm", "args"}
RUN_OUTPUTS = ("trajectory.tum", "timing.json", "config_used.yaml", "ape.json", "ape.png")
STAGES = (("local_map", "local map"), ("trajectory_update", "trajectory update"),
          ("prior_update", "prior update"), ("visual_frontend", "visual front end"),
          ("visual_update", "visual update"), ("others", "others"))
MAIN_HEADERS = ("sequence", "setup", "APE RMSE [m]", "processing time [s]", "real-time factor",
                "peak RSS [MiB]", "status")
STAGE_HEADERS = ("sequence", "setup") + tuple(label for _, label in STAGES) + ("total",)
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


class BenchmarkError(Exception):
    """A bad RUNS.yaml or command line (exit code 2)."""


@dataclass
class RunSpec:
    """One entry of RUNS.yaml with its paths resolved."""

    name: str
    bag: Path
    config: Path
    ground_truth: Path
    setup: str
    position_only: bool = False
    lever_arm: list | None = None
    args: list = field(default_factory=list)


def resolve_path(value, base_dir):
    """Resolves a RUNS.yaml path: absolute as is, else in base_dir if it exists there, else in the
    repository root if it exists there, else relative to base_dir (reported missing later)."""
    path = Path(str(value)).expanduser()
    if path.is_absolute():
        return path
    for base in (base_dir, REPO_ROOT):
        if (base / path).exists():
            return (base / path).resolve()
    return (base_dir / path).resolve()


def _require(condition, message):
    """Raises BenchmarkError(message) unless condition."""
    if not condition:
        raise BenchmarkError(message)


def _parse_lever_arm(value, where):
    """Returns the lever arm as three floats (None for [0, 0, 0] or absent)."""
    if value is None:
        return None
    _require(isinstance(value, list) and len(value) == 3
             and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value),
             f"{where}: lever_arm must be a list of three numbers, got {value!r}")
    lever_arm = [float(v) for v in value]
    return None if lever_arm == [0.0, 0.0, 0.0] else lever_arm


def parse_run(entry, index, base_dir):
    """Validates one RUNS.yaml entry and returns its RunSpec."""
    where = f"runs[{index}]"
    _require(isinstance(entry, dict), f"{where}: expected a mapping, got {entry!r}")
    unknown = sorted(set(entry) - RUN_KEYS)
    _require(not unknown, f"{where}: unknown keys {unknown} (known: {sorted(RUN_KEYS)})")
    for key in ("name", "bag", "config"):
        _require(entry.get(key) not in (None, ""), f"{where}: '{key}' is required")
    name = str(entry["name"])
    where = f"run {name!r}"
    _require(NAME_PATTERN.match(name) is not None,
             f"{where}: the name must be usable as a folder name ([A-Za-z0-9_.+-])")
    bag = resolve_path(entry["bag"], base_dir)
    config = resolve_path(entry["config"], base_dir)
    ground_truth = entry.get("ground_truth")
    ground_truth = (bag.parent / "ground_truth.tum" if ground_truth is None
                    else resolve_path(ground_truth, base_dir))
    position_only = entry.get("position_only", False)
    _require(isinstance(position_only, bool), f"{where}: position_only must be true or false")
    args = entry.get("args", [])
    _require(isinstance(args, list), f"{where}: args must be a list, got {args!r}")
    return RunSpec(name=name, bag=bag, config=config, ground_truth=ground_truth,
                   setup=str(entry.get("setup") or Path(str(entry["config"])).stem),
                   position_only=position_only,
                   lever_arm=_parse_lever_arm(entry.get("lever_arm"), where),
                   args=[str(arg) for arg in args])


def load_runs(path):
    """Reads RUNS.yaml; returns the list of RunSpec (names unique)."""
    path = Path(path)
    _require(path.is_file(), f"{path}: no such file")
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as error:
        raise BenchmarkError(f"{path}: not valid YAML: {error}") from None
    _require(isinstance(document, dict) and isinstance(document.get("runs"), list)
             and document["runs"], f"{path}: expected a top-level 'runs:' list with entries")
    base_dir = path.resolve().parent
    runs = [parse_run(entry, index, base_dir) for index, entry in enumerate(document["runs"])]
    names = [run.name for run in runs]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    _require(not duplicates, f"{path}: duplicate run names {duplicates}")
    return runs


def check_template(template):
    """Raises BenchmarkError if the runner template is empty or has an unknown placeholder."""
    _require(shlex.split(template), "the runner template is empty")
    unknown = sorted(set(re.findall(r"\{(\w*)\}", template)) - set(PLACEHOLDERS))
    _require(not unknown, f"unknown placeholders {unknown} in the runner template "
                          f"(known: {', '.join('{' + p + '}' for p in PLACEHOLDERS)})")


def runner_command(template, spec, out_dir):
    """Returns the argv of one run: the template's words with placeholders filled, then args."""
    values = {"config": str(spec.config), "bag": str(spec.bag), "out": str(out_dir),
              "name": spec.name}
    words = []
    for word in shlex.split(template):
        for key, value in values.items():
            word = word.replace("{" + key + "}", value)
        words.append(word)
    return words + list(spec.args)


# A small process between the benchmark and the runner. On Linux a child's ru_maxrss starts at the
# RSS of the process it was forked from (exec records the old address space's high-water mark),
# so forking the runner straight from this interpreter (numpy, evo, matplotlib: ~90 MiB) would
# inflate every reading. This shim (python -I -S, ~7 MiB) forks and execs the runner, waits for it
# and writes "exit_status max_rss_kib" to the file descriptor given as its first argument.
RUSAGE_SHIM = """
import os, signal, sys
fd = int(sys.argv[1])
os.set_inheritable(fd, False)
try:
    pid = os.fork()
except OSError as error:
    sys.stderr.write(f"cannot start the runner: {error}\\n")
    sys.exit(127)
if pid == 0:
    try:
        os.execvp(sys.argv[2], sys.argv[2:])
    except OSError as error:
        sys.stderr.write(f"cannot start the runner {sys.argv[2]!r}: {error}\\n")
        os._exit(127)
signal.signal(signal.SIGINT, signal.SIG_IGN)  # the runner gets Ctrl-C itself; report its end
_, status, usage = os.wait4(pid, 0)
os.write(fd, f"{os.waitstatus_to_exitcode(status)} {usage.ru_maxrss}".encode())
"""


def execute(command, log_path):
    """Runs command with stdout+stderr to log_path; returns exit code, wall time, peak RSS.

    The exit code is negative for a runner killed by a signal; the peak RSS (MiB) is the
    runner's and its waited-for descendants' (ru_maxrss of the runner process).
    """
    read_end, write_end = os.pipe()
    with open(log_path, "wb") as log, os.fdopen(read_end, "rb") as report:
        log.write(f"$ {shlex.join(command)}\n".encode())
        log.flush()
        start = time.monotonic()
        try:
            process = subprocess.Popen(
                [sys.executable, "-I", "-S", "-c", RUSAGE_SHIM, str(write_end), *command],
                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                pass_fds=(write_end,))
        finally:
            os.close(write_end)
        shim_code = process.wait()
        wall_time = time.monotonic() - start
        fields = report.read().decode().split()
    if len(fields) != 2:  # the runner never started (or the shim died)
        return {"exit_code": shim_code or 127, "wall_time_s": wall_time, "peak_rss_mib": None}
    return {"exit_code": int(fields[0]), "wall_time_s": wall_time,
            "peak_rss_mib": int(fields[1]) / 1024.0}


def load_timing(path):
    """Returns timing.json as a dict, None if absent; raises ValueError if unreadable."""
    if not path.is_file():
        return None
    try:
        timing = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: unreadable timing.json: {error}") from None
    if not isinstance(timing, dict):
        raise ValueError(f"{path}: timing.json is not a JSON object")
    return timing


def _number(value):
    """Returns value as a float if it is a number, else None."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return None


def timing_figures(timing, wall_time, associated_span):
    """Returns (processing time, real-time factor, data duration) of one run.

    Processing time: timing["total"], else the measured wall time. Real-time factor: the file's
    value, else total / data_duration, else total / the ground-truth span of the trajectory.
    """
    timing = timing or {}
    total = _number(timing.get("total"))
    total = wall_time if total is None else total
    duration = _number(timing.get("data_duration"))
    rtf = _number(timing.get("real_time_factor"))
    if rtf is None and total is not None:
        span = duration if duration else associated_span
        rtf = total / span if span else None
    return total, rtf, duration


def _new_record(spec, command):
    """The result record of one run before it ran."""
    return {"name": spec.name, "setup": spec.setup, "bag": str(spec.bag),
            "config": str(spec.config), "ground_truth": str(spec.ground_truth),
            "command": command, "ok": True, "status": "OK", "message": "", "skipped": False,
            "exit_code": None, "wall_time_s": None, "peak_rss_mib": None,
            "processing_time_s": None, "real_time_factor": None, "data_duration_s": None,
            "stages": None, "ape": None}


def _fail(record, status, message):
    """Marks a record FAILED and returns it."""
    record.update(ok=False, status=f"FAILED ({status})", message=message)
    return record


def _missing_input(spec):
    """Returns a message naming the first missing input of a run, or ''."""
    for label, path in (("bag", spec.bag), ("config", spec.config),
                        ("ground truth", spec.ground_truth)):
        if not path.exists():
            return f"{label} not found: {path}"
    return ""


def _run_estimator(record, command, run_dir):
    """Runs the estimator (stale outputs removed first); stores its measurements in the record."""
    for output in RUN_OUTPUTS:
        (run_dir / output).unlink(missing_ok=True)
    measured = execute(command, run_dir / "run.log")
    (run_dir / "run.json").write_text(json.dumps(dict(measured, command=command), indent=2) + "\n")
    record.update(exit_code=measured["exit_code"], wall_time_s=measured["wall_time_s"],
                  peak_rss_mib=measured["peak_rss_mib"])


def _reuse_measurements(record, run_dir):
    """With --skip-existing: takes the wall time and RSS of the earlier run from run.json."""
    record["skipped"] = True
    try:
        measured = json.loads((run_dir / "run.json").read_text())
    except (OSError, json.JSONDecodeError):
        return
    record.update(exit_code=measured.get("exit_code"), wall_time_s=measured.get("wall_time_s"),
                  peak_rss_mib=measured.get("peak_rss_mib"))


def _score(record, spec, run_dir, with_plot):
    """Evaluates trajectory.tum and reads timing.json into the record."""
    try:
        evaluation = ev.run_evaluation(run_dir / "trajectory.tum", spec.ground_truth,
                                       position_only=spec.position_only,
                                       lever_arm=spec.lever_arm, label=spec.name)
    except ev.EvaluationError as error:
        return _fail(record, "evaluation", str(error))
    ev.write_outputs(evaluation, run_dir, with_plot)
    record["ape"] = evaluation.result
    first, last = evaluation.result["time_range"]["associated"]
    try:
        timing = load_timing(run_dir / "timing.json")
    except ValueError as error:
        timing, record["message"] = None, str(error)
    total, rtf, duration = timing_figures(timing, record["wall_time_s"], last - first)
    stages = (timing or {}).get("stages")
    record.update(processing_time_s=total, real_time_factor=rtf, data_duration_s=duration,
                  stages=stages if isinstance(stages, dict) else None)
    return record


def run_one(spec, out_root, template, skip_existing=False, with_plot=True):
    """Runs, evaluates and times one RunSpec; returns its result record (never raises)."""
    run_dir = (out_root / spec.name).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    command = runner_command(template, spec, run_dir)
    record = _new_record(spec, command)
    missing = _missing_input(spec)
    if missing:
        return _fail(record, "missing input", missing)
    if skip_existing and (run_dir / "trajectory.tum").is_file():
        _reuse_measurements(record, run_dir)
    else:
        _run_estimator(record, command, run_dir)
        if record["exit_code"] != 0:
            code = record["exit_code"]
            reason = f"signal {-code}" if code < 0 else f"exit {code}"
            return _fail(record, reason, f"runner ended with {reason}, see {run_dir / 'run.log'}")
    if not (run_dir / "trajectory.tum").is_file():
        return _fail(record, "no trajectory", f"the runner exited 0 but wrote no "
                                              f"{run_dir / 'trajectory.tum'}")
    return _score(record, spec, run_dir, with_plot)


def _cell(value, digits):
    """Formats a table cell: '-' for None, else a fixed-point number."""
    return "-" if value is None else f"{value:.{digits}f}"


def main_rows(records):
    """Rows of the main table."""
    rows = []
    for record in records:
        rmse = record["ape"]["translation_m"]["rmse"] if record["ape"] else None
        rows.append((record["name"], record["setup"], _cell(rmse, 4),
                     _cell(record["processing_time_s"], 2), _cell(record["real_time_factor"], 3),
                     _cell(record["peak_rss_mib"], 1), record["status"]))
    return rows


def stage_rows(records):
    """Rows of the per-stage table (timing.json seconds; paper's Table VIII layout)."""
    rows = []
    for record in records:
        stages = record["stages"] or {}
        cells = [_cell(_number(stages.get(key)), 3) for key, _ in STAGES]
        rows.append((record["name"], record["setup"], *cells,
                     _cell(record["processing_time_s"] if record["ok"] else None, 3)))
    return rows


def _alignments(headers):
    """Left-aligns the text columns (sequence, setup, status), right-aligns numbers."""
    return ["<" if header in ("sequence", "setup", "status") else ">" for header in headers]


def format_plain(headers, rows):
    """An aligned plain-text table."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(headers, *rows)]
    aligns = _alignments(headers)

    def line(cells):
        return "  ".join(f"{cell:{a}{w}}" for cell, a, w in zip(cells, aligns, widths)).rstrip()

    return "\n".join([line(headers), line("-" * w for w in widths)] + [line(r) for r in rows])


def format_markdown(headers, rows):
    """A Markdown table."""
    rule = ["---:" if a == ">" else "---" for a in _alignments(headers)]
    lines = [headers, rule] + list(rows)
    return "\n".join("| " + " | ".join(str(cell) for cell in cells) + " |" for cells in lines)


def failure_lines(records):
    """One line per failed run (or run with a warning) with its message."""
    return [f"{r['name']}: {r['message']}" for r in records if r["message"]]


def write_reports(records, out_root, runs_path):
    """Writes out_root/results.md and out_root/results.json; returns their paths."""
    markdown = [f"# Benchmark: {runs_path}", "", format_markdown(MAIN_HEADERS, main_rows(records)),
                "", "## Processing time per stage [s]", "",
                format_markdown(STAGE_HEADERS, stage_rows(records))]
    notes = failure_lines(records)
    if notes:
        markdown += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    md_path, json_path = out_root / "results.md", out_root / "results.json"
    md_path.write_text("\n".join(markdown) + "\n", encoding="utf-8")
    summary = {"runs_file": str(runs_path), "failed": sum(not r["ok"] for r in records),
               "runs": records}
    json_path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return md_path, json_path


def print_report(records, written):
    """Prints both tables, the notes and where the reports went."""
    print(format_plain(MAIN_HEADERS, main_rows(records)))
    print()
    print("processing time per stage [s] (timing.json)")
    print(format_plain(STAGE_HEADERS, stage_rows(records)))
    notes = failure_lines(records)
    if notes:
        print()
        print("\n".join(notes))
    failed = sum(not r["ok"] for r in records)
    print()
    print(f"{len(records)} run{'' if len(records) == 1 else 's'}: {len(records) - failed} OK, "
          f"{failed} FAILED; wrote "
          + ", ".join(str(path) for path in written))


def parse_args(argv):
    """The command line of scripts/benchmark."""
    parser = argparse.ArgumentParser(
        prog="benchmark", epilog=__doc__.split("\n\n")[2],
        description="Runs the estimator on the (bag, config) pairs of RUNS.yaml, evaluates each "
                    "run and prints one table.")
    parser.add_argument("runs", type=Path, help="RUNS.yaml: a 'runs:' list of name, bag, config "
                        "[, ground_truth, setup, position_only, lever_arm, args]")
    parser.add_argument("--out", type=Path,
                        help="results folder (default: benchmark_results/<RUNS stem>)")
    parser.add_argument("--runner", default=DEFAULT_RUNNER,
                        help="command template with {config} {bag} {out} {name}; a run's args are "
                             "appended (default: %(default)s)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these runs")
    parser.add_argument("--skip-existing", action="store_true",
                        help="do not rerun runs whose DIR/<name>/trajectory.tum exists; "
                             "evaluate them again")
    parser.add_argument("--plot", action=argparse.BooleanOptionalAction, default=True,
                        help="write DIR/<name>/ape.png for each run (default: on)")
    return parser.parse_args(argv)


def select_runs(runs, only):
    """Returns the runs named in ``only`` (all if None), in RUNS.yaml order."""
    if not only:
        return runs
    unknown = sorted(set(only) - {run.name for run in runs})
    _require(not unknown, f"--only: no runs named {unknown} (known: {[r.name for r in runs]})")
    return [run for run in runs if run.name in only]


def main(argv=None):
    """Entry point of scripts/benchmark; returns the exit code."""
    args = parse_args(argv)
    try:
        check_template(args.runner)
        runs = select_runs(load_runs(args.runs), args.only)
    except BenchmarkError as error:
        print(f"benchmark: error: {error}", file=sys.stderr)
        return 2
    out_root = (args.out or Path("benchmark_results") / args.runs.stem).resolve()
    out_root.mkdir(parents=True, exist_ok=True)
    records = []
    for index, spec in enumerate(runs, start=1):
        print(f"[{index}/{len(runs)}] {spec.name} ...", file=sys.stderr, flush=True)
        records.append(run_one(spec, out_root, args.runner, args.skip_existing, args.plot))
        print(f"[{index}/{len(runs)}] {spec.name}: {records[-1]['status']}", file=sys.stderr,
              flush=True)
    print_report(records, write_reports(records, out_root, args.runs.resolve()))
    return 0 if all(record["ok"] for record in records) else 1


if __name__ == "__main__":
    sys.exit(main())
