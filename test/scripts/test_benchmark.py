"""Tests of scripts/benchmark (clic_eval.benchmark) with a fake estimator runner."""

import json
import math
import subprocess
import sys
import tempfile
import textwrap
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts" / "python"))

from clic_eval import benchmark as bm  # noqa: E402

T0 = 1_600_000_000.0
NOISE = 0.05  # m, alternating sign along x: RMSE exactly NOISE before alignment
TIMING = {"stages": {"local_map": 1.0, "trajectory_update": 2.0, "prior_update": 0.5,
                     "others": 0.5, "extra_stage": 0.25}, "total": 4.0, "data_duration": 20.0}
ALLOC_MIB = 80

# The fake estimator: trajectory.tum = ground truth (next to the bag) + NOISE, timing.json,
# config_used.yaml. Options select failures. Standard library only, so it starts fast.
FAKE_RUNNER = textwrap.dedent(f"""\
    #!{sys.executable}
    import argparse, json, shutil, sys
    from pathlib import Path
    parser = argparse.ArgumentParser()
    for option in ("--config", "--bag", "--out", "--name"):
        parser.add_argument(option, required=True)
    parser.add_argument("--exit-code", type=int, default=0)
    parser.add_argument("--no-trajectory", action="store_true")
    parser.add_argument("--no-duration", action="store_true")
    parser.add_argument("--alloc-mib", type=int, default=0)
    args = parser.parse_args()
    print("fake runner for", args.name, "bag", args.bag)
    ballast = b"x" * (args.alloc_mib << 20)  # touched memory: shows up in the peak RSS
    if args.exit_code:
        print("fake failure", file=sys.stderr)
        sys.exit(args.exit_code)
    out = Path(args.out)
    if not args.no_trajectory:
        lines = []
        gt = Path(args.bag).parent / "ground_truth.tum"
        for i, line in enumerate(l for l in gt.read_text().splitlines() if l[:1] != "#"):
            v = [float(f) for f in line.split()]
            v[1] += {NOISE} * (1 if i % 2 else -1)
            lines.append(" ".join(repr(x) for x in v))
        (out / "trajectory.tum").write_text("\\n".join(lines) + "\\n")
    timing = {json.dumps(TIMING)}
    if args.no_duration:
        del timing["data_duration"]
    (out / "timing.json").write_text(json.dumps(timing))
    shutil.copy(args.config, out / "config_used.yaml")
""")

RUNS_YAML = textwrap.dedent("""\
    runs:
      - name: seq_good
        bag: data/seq_a/sequence.bag
        config: cfg/clio.yaml
        args: ["--alloc-mib", "{alloc}"]
      - name: seq_fail
        bag: data/seq_a/sequence.bag
        config: cfg/clio.yaml
        args: ["--exit-code", "3"]
      - name: seq_nodur
        bag: data/seq_b/sequence.bag
        config: cfg/clio.yaml
        ground_truth: data/seq_b/ground_truth.tum
        setup: custom
        lever_arm: [0, 0, 0]
        args: ["--no-duration"]
      - name: seq_notraj
        bag: data/seq_a/sequence.bag
        config: cfg/clio.yaml
        args: ["--no-trajectory"]
""").format(alloc=ALLOC_MIB)


def write_ground_truth(path, seconds=20.0, rate=100.0):
    """A planar loop with a yaw that follows it, as TUM."""
    lines = ["# t x y z qx qy qz qw"]
    for i in range(int(seconds * rate)):
        t = i / rate
        yaw = 0.3 * t
        lines.append(f"{T0 + t:.6f} {8 * math.cos(yaw):.9f} {8 * math.sin(yaw):.9f} "
                     f"{0.05 * t:.9f} 0 0 {math.sin(yaw / 2):.9f} {math.cos(yaw / 2):.9f}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def run_benchmark(*args):
    """Runs scripts/benchmark; returns the CompletedProcess."""
    return subprocess.run([str(REPO / "scripts" / "benchmark"), *map(str, args)],
                          capture_output=True, text=True, timeout=300, check=False)


class BenchmarkTest(unittest.TestCase):
    """One benchmark of four fake runs (one good, three failing in different ways)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="clic_benchmark_test_")
        root = cls.dir = Path(cls.tmp.name).resolve()
        for sequence in ("seq_a", "seq_b"):
            (root / "data" / sequence).mkdir(parents=True)
            (root / "data" / sequence / "sequence.bag").write_bytes(b"")
            write_ground_truth(root / "data" / sequence / "ground_truth.tum")
        (root / "cfg").mkdir()
        (root / "cfg" / "clio.yaml").write_text("estimator: {eta: 4}\n")
        cls.runner = root / "fake_runner.py"
        cls.runner.write_text(FAKE_RUNNER)
        cls.runner.chmod(0o755)
        cls.template = (f"{cls.runner} --config {{config}} --bag {{bag}} --out {{out}} "
                        "--name {name}")
        cls.runs = root / "runs.yaml"
        cls.runs.write_text(RUNS_YAML)
        cls.out = root / "results"
        cls.process = run_benchmark(cls.runs, "--out", cls.out, "--runner", cls.template)
        results_path = cls.out / "results.json"
        cls.results = json.loads(results_path.read_text()) if results_path.is_file() else None

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def record(self, name):
        """The results.json record of one run."""
        self.assertIsNotNone(self.results, self.process.stderr)
        return next(r for r in self.results["runs"] if r["name"] == name)

    def table_row(self, name):
        """The printed main-table row of one run, split into cells."""
        for line in self.process.stdout.splitlines():
            if line.startswith(name + " "):
                return line.split()
        self.fail(f"no table row for {name} in:\n{self.process.stdout}")

    def test_exit_code_is_non_zero_because_runs_failed(self):
        self.assertEqual(self.process.returncode, 1, self.process.stderr)

    def test_table_lists_every_run(self):
        self.assertIn("APE RMSE [m]", self.process.stdout)
        for name in ("seq_good", "seq_fail", "seq_nodur", "seq_notraj"):
            self.assertIn(name, self.process.stdout)

    def test_good_run_has_injected_rmse_and_timing(self):
        good = self.record("seq_good")
        self.assertTrue(good["ok"])
        self.assertEqual(good["setup"], "clio")  # the config file's stem
        self.assertAlmostEqual(good["ape"]["translation_m"]["rmse"], NOISE, delta=1e-3)
        self.assertEqual(good["processing_time_s"], TIMING["total"])
        self.assertAlmostEqual(good["real_time_factor"],
                               TIMING["total"] / TIMING["data_duration"], places=12)
        self.assertEqual(self.table_row("seq_good")[2:5], ["0.0500", "4.00", "0.200"])
        self.assertEqual(self.table_row("seq_good")[-1], "OK")
        for output in ("trajectory.tum", "timing.json", "config_used.yaml", "run.log",
                       "ape.json", "ape.png"):
            self.assertTrue((self.out / "seq_good" / output).is_file(), output)

    def test_peak_rss_is_the_childs(self):
        good, nodur = self.record("seq_good"), self.record("seq_nodur")
        self.assertGreater(good["peak_rss_mib"], ALLOC_MIB)
        self.assertGreater(nodur["peak_rss_mib"], 0.0)
        self.assertLess(nodur["peak_rss_mib"], ALLOC_MIB)

    def test_rtf_falls_back_to_the_ground_truth_span(self):
        nodur = self.record("seq_nodur")
        self.assertTrue(nodur["ok"])
        self.assertEqual(nodur["setup"], "custom")
        first, last = nodur["ape"]["time_range"]["associated"]
        self.assertAlmostEqual(last - first, 19.99, places=3)
        self.assertAlmostEqual(nodur["real_time_factor"], TIMING["total"] / (last - first))

    def test_failing_runner_is_reported_with_its_exit_code(self):
        failed = self.record("seq_fail")
        self.assertFalse(failed["ok"])
        self.assertEqual(failed["exit_code"], 3)
        self.assertGreater(failed["peak_rss_mib"], 0.0)
        self.assertIn("FAILED (exit 3)", " ".join(self.table_row("seq_fail")))
        self.assertIn("fake failure", (self.out / "seq_fail" / "run.log").read_text())

    def test_missing_trajectory_after_zero_exit_fails(self):
        notraj = self.record("seq_notraj")
        self.assertEqual(notraj["exit_code"], 0)
        self.assertIn("FAILED (no trajectory)", notraj["status"])
        self.assertIn("trajectory.tum", notraj["message"])

    def test_stage_table_and_markdown(self):
        stdout = self.process.stdout
        self.assertIn("local map", stdout)
        self.assertIn("trajectory update", stdout)
        stage_row = [line for line in stdout.splitlines() if line.startswith("seq_good ")][1]
        # A LiDAR-inertial run has no visual stages: "-" in their columns.
        self.assertEqual(stage_row.split()[2:], ["1.000", "2.000", "0.500", "-", "-", "0.500", "4.000"])
        markdown = (self.out / "results.md").read_text()
        self.assertIn("| sequence | setup | APE RMSE [m] |", markdown)
        self.assertIn("| seq_fail | clio | - |", markdown)
        self.assertEqual(self.record("seq_good")["stages"]["extra_stage"], 0.25)

    def test_skip_existing_reevaluates_without_running(self):
        out = self.dir / "skip"
        first = run_benchmark(self.runs, "--out", out, "--runner", self.template,
                              "--only", "seq_good", "--no-plot")
        self.assertEqual(first.returncode, 0, first.stdout + first.stderr)
        again = run_benchmark(self.runs, "--out", out, "--runner", "false", "--only",
                              "seq_good", "--skip-existing", "--no-plot")
        self.assertEqual(again.returncode, 0, again.stdout + again.stderr)
        self.assertIn("0.0500", again.stdout)
        self.assertNotIn("seq_fail", again.stdout)
        rerun = run_benchmark(self.runs, "--out", out, "--runner", "false", "--only",
                              "seq_good", "--no-plot")
        self.assertEqual(rerun.returncode, 1)  # without --skip-existing "false" does run
        self.assertIn("FAILED (exit 1)", rerun.stdout)

    def test_bad_runs_files_are_rejected(self):
        duplicate = self.dir / "duplicate.yaml"
        duplicate.write_text("runs:\n  - {name: a, bag: x.bag, config: c.yaml}\n"
                             "  - {name: a, bag: y.bag, config: c.yaml}\n")
        with self.assertRaisesRegex(bm.BenchmarkError, "duplicate run names"):
            bm.load_runs(duplicate)
        typo = self.dir / "typo.yaml"
        typo.write_text("runs:\n  - {name: a, bag: x.bag, config: c.yaml, lever: [0, 0, 0]}\n")
        with self.assertRaisesRegex(bm.BenchmarkError, "unknown keys"):
            bm.load_runs(typo)
        self.assertEqual(bm.main([str(duplicate), "--out", str(self.dir / "dup")]), 2)
        with self.assertRaisesRegex(bm.BenchmarkError, "unknown placeholders"):
            bm.check_template("runner --cfg {configg}")

    def test_paths_resolve_next_to_runs_file_then_in_the_repository(self):
        self.assertEqual(bm.resolve_path("cfg/clio.yaml", self.dir), self.dir / "cfg" / "clio.yaml")
        self.assertEqual(bm.resolve_path("package.xml", self.dir), REPO / "package.xml")
        spec = bm.load_runs(self.runs)[0]
        self.assertEqual(spec.ground_truth, self.dir / "data" / "seq_a" / "ground_truth.tum")
        command = bm.runner_command("run {name} --out {out}", spec, Path("/o/seq_good"))
        self.assertEqual(command, ["run", "seq_good", "--out", "/o/seq_good", "--alloc-mib",
                                   str(ALLOC_MIB)])


if __name__ == "__main__":
    unittest.main()
