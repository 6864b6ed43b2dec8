#!/usr/bin/env python3
"""tools/bench-compare on small hand-written Google Benchmark JSON files.

    python3 bench_compare_test.py PATH/TO/bench-compare

Each case writes its files into a temporary folder, runs the tool as CI would and checks the
exit status and what it prints.
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = None  # set from the command line


def run(name, time, unit="ms", cpu=None):
    """One benchmark run as Google Benchmark writes it (without repetitions)."""
    return {"name": name, "run_name": name, "run_type": "iteration", "repetitions": 1,
            "iterations": 10, "real_time": time, "cpu_time": time if cpu is None else cpu,
            "time_unit": unit}


def repetition(name, time, index):
    entry = run(name, time)
    entry.update({"repetitions": 5, "repetition_index": index})
    return entry


def aggregate(name, kind, time):
    return {"name": f"{name}_{kind}", "run_name": name, "run_type": "aggregate", "repetitions": 5,
            "aggregate_name": kind, "real_time": time, "cpu_time": time, "time_unit": "ms"}


def document(*benchmarks):
    return {"context": {"num_cpus": 2}, "benchmarks": list(benchmarks)}


class BenchCompareTest(unittest.TestCase):
    def setUp(self):
        self.folder = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.folder.cleanup()

    def write(self, name, content):
        path = os.path.join(self.folder.name, name)
        with open(path, "w", encoding="utf-8") as stream:
            stream.write(content if isinstance(content, str) else json.dumps(content))
        return path

    def compare(self, baseline, new, *options):
        result = subprocess.run([sys.executable, TOOL, self.write("base.json", baseline),
                                 self.write("new.json", new), *options],
                                capture_output=True, text=True, check=False)
        return result.returncode, result.stdout, result.stderr

    def verdict(self, stdout, name):
        rows = [line.split() for line in stdout.splitlines() if line.startswith(name + " ")]
        self.assertEqual(len(rows), 1, stdout)
        return rows[0][-1]

    def test_slower_beyond_the_tolerance_fails(self):
        code, out, _ = self.compare(document(run("BM_A", 10.0)), document(run("BM_A", 11.5)))
        self.assertEqual(code, 1, out)
        self.assertEqual(self.verdict(out, "BM_A"), "SLOWER")
        self.assertIn("1.150", out)

    def test_within_the_tolerance_passes(self):
        code, out, _ = self.compare(document(run("BM_A", 10.0)), document(run("BM_A", 10.9)))
        self.assertEqual(code, 0, out)
        self.assertEqual(self.verdict(out, "BM_A"), "same")

    def test_tolerance_option(self):
        code, out, _ = self.compare(document(run("BM_A", 10.0)), document(run("BM_A", 10.9)), "--tolerance", "5%")
        self.assertEqual(code, 1, out)
        code, out, _ = self.compare(document(run("BM_A", 10.0)), document(run("BM_A", 11.5)), "--tolerance", "20")
        self.assertEqual(code, 0, out)

    def test_faster_passes(self):
        code, out, _ = self.compare(document(run("BM_A", 10.0)), document(run("BM_A", 5.0)))
        self.assertEqual(code, 0, out)
        self.assertEqual(self.verdict(out, "BM_A"), "faster")

    def test_units_are_converted(self):
        code, out, _ = self.compare(document(run("BM_A", 2.0, "ms")), document(run("BM_A", 2000.0, "us")))
        self.assertEqual(code, 0, out)
        self.assertEqual(self.verdict(out, "BM_A"), "same")

    def test_metric_choice(self):
        baseline = document(run("BM_A", 10.0, cpu=10.0))
        new = document(run("BM_A", 20.0, cpu=10.0))  # wall time doubled by a loaded machine
        self.assertEqual(self.compare(baseline, new)[0], 0)
        self.assertEqual(self.compare(baseline, new, "--metric", "real_time")[0], 1)

    def test_benchmarks_in_one_file_only_are_listed(self):
        code, out, _ = self.compare(document(run("BM_A", 1.0), run("BM_Gone", 1.0)),
                                    document(run("BM_A", 1.0), run("BM_Added", 9.0)))
        self.assertEqual(code, 0, out)
        self.assertIn("only in the baseline: BM_Gone", out)
        self.assertIn("only in the new run: BM_Added", out)

    def test_median_aggregate_is_used(self):
        # The mean is pulled up by one outlier; the median is what gets compared.
        baseline = document(aggregate("BM_A", "mean", 10.0), aggregate("BM_A", "median", 10.0),
                            aggregate("BM_A", "stddev", 0.1))
        new = document(aggregate("BM_A", "mean", 30.0), aggregate("BM_A", "median", 10.5),
                       aggregate("BM_A", "stddev", 20.0))
        code, out, _ = self.compare(baseline, new)
        self.assertEqual(code, 0, out)
        self.assertIn("1.050", out)

    def test_median_of_repetitions_without_aggregates(self):
        baseline = document(*(repetition("BM_A", t, i) for i, t in enumerate([10.0, 10.2, 9.8])))
        new = document(*(repetition("BM_A", t, i) for i, t in enumerate([10.1, 50.0, 9.9])))
        code, out, _ = self.compare(baseline, new)
        self.assertEqual(code, 0, out)
        self.assertIn("1.010", out)

    def test_aggregate_wins_over_repetitions(self):
        new = document(*(repetition("BM_A", t, i) for i, t in enumerate([10.0, 30.0, 30.0])),
                       aggregate("BM_A", "median", 30.0))
        code, out, _ = self.compare(document(run("BM_A", 10.0)), new)
        self.assertEqual(code, 1, out)

    def test_errored_runs_are_ignored(self):
        broken = run("BM_Broken", 1.0)
        broken.update({"error_occurred": True, "error_message": "setup failed"})
        code, out, _ = self.compare(document(run("BM_A", 1.0), run("BM_Broken", 1.0)),
                                    document(run("BM_A", 1.0), broken))
        self.assertEqual(code, 0, out)
        self.assertIn("only in the baseline: BM_Broken", out)

    def test_malformed_json_names_the_file(self):
        code, _, err = self.compare("{\"benchmarks\": [", document(run("BM_A", 1.0)))
        self.assertEqual(code, 2)
        self.assertIn("base.json", err)
        self.assertIn("not JSON", err)

    def test_json_that_is_not_a_benchmark_output(self):
        code, _, err = self.compare(document(run("BM_A", 1.0)), {"results": []})
        self.assertEqual(code, 2)
        self.assertIn("new.json", err)

    def test_missing_time_field(self):
        entry = run("BM_A", 1.0)
        del entry["cpu_time"]
        code, _, err = self.compare(document(run("BM_A", 1.0)), document(entry))
        self.assertEqual(code, 2)
        self.assertIn("new.json", err)
        self.assertIn("cpu_time", err)

    def test_missing_file(self):
        result = subprocess.run([sys.executable, TOOL, os.path.join(self.folder.name, "absent.json"),
                                 self.write("new.json", document())], capture_output=True, text=True, check=False)
        self.assertEqual(result.returncode, 2)
        self.assertIn("absent.json", result.stderr)

    def test_bad_tolerance(self):
        code, _, err = self.compare(document(), document(), "--tolerance", "ten")
        self.assertEqual(code, 2)
        self.assertIn("--tolerance", err)


if __name__ == "__main__":
    TOOL = sys.argv.pop(1)
    unittest.main()
