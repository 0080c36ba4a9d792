#!/usr/bin/env python3
"""compare_bench.py on tiny Google Benchmark outputs: usage compare_bench_test.py SCRIPT DATA_DIR."""

import os
import subprocess
import sys
import unittest

SCRIPT, DATA = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])


def run(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, cwd=DATA)
    return p.returncode, p.stdout, p.stderr


def row(stdout, *first_cells):
    """The table row starting with these cells (split on whitespace)."""
    for line in stdout.splitlines():
        cells = line.split()
        if cells[: len(first_cells)] == list(first_cells):
            return cells
    raise AssertionError(f"no row {first_cells} in:\n{stdout}")


class TwoFiles(unittest.TestCase):
    def setUp(self):
        self.code, self.out, self.err = run("bench_baseline.json", "bench_candidate.json")

    def test_median_aggregate_wins_over_repetitions(self):
        # baseline naive: repetitions 10, 12, 30 but median aggregate 11.5; candidate: 11, 11, 11
        self.assertEqual(row(self.out, "BM_Count/naive/64")[1:4], ["11.5", "11", "0.957"])
        self.assertEqual(len(row(self.out, "BM_Count/naive/64")), 4)  # within 5 %: no flag

    def test_median_over_repetitions_and_units(self):
        self.assertEqual(row(self.out, "BM_Count/fast/64")[1:], ["1", "0.5", "0.500", "faster"])
        self.assertEqual(row(self.out, "BM_Count/fft/64")[1:], ["2", "3", "1.500", "SLOWER"])  # us and ns to ms

    def test_unmatched_and_errored_benchmarks_are_named(self):
        self.assertIn("only in baseline: BM_OnlyBaseline/1", self.out)
        self.assertIn("only in candidate: BM_OnlyCandidate/1", self.out)
        self.assertIn("BM_Count/integral/64", self.err)
        self.assertEqual(self.code, 0)

    def test_fail_on_slower_and_threshold(self):
        self.assertEqual(run("bench_baseline.json", "bench_candidate.json", "--fail-on-slower")[0], 1)
        code, out, _ = run("bench_baseline.json", "bench_candidate.json", "--fail-on-slower", "--threshold", "0.6")
        self.assertEqual(code, 0)
        self.assertEqual(len(row(out, "BM_Count/fft/64")), 4)


class VsNaive(unittest.TestCase):
    def test_kernels_from_names(self):
        code, out, _ = run("--vs-naive", "bench_baseline.json")
        self.assertEqual(code, 0)
        self.assertEqual(row(out, "BM_Count/*/64", "fast")[2:], ["1", "11.50", "same", "file"])
        self.assertEqual(row(out, "BM_Count/*/64", "fft")[2:4], ["2", "5.75"])
        self.assertEqual(row(out, "BM_Count/*/128", "bitand")[2:], ["4", "25.00", "counter"])

    def test_kernels_from_labels(self):
        code, out, _ = run("--vs-naive", "bench_labels.json")
        self.assertEqual(code, 0)
        self.assertEqual(row(out, "BM_Pipeline/two_finger", "fast")[2:4], ["0.5", "20.00"])
        self.assertEqual(row(out, "BM_Pipeline/vacuum", "fft")[2:4], ["1", "4.00"])


class BadInput(unittest.TestCase):
    def test_malformed_json_names_the_file(self):
        code, _, err = run("bench_baseline.json", "bench_malformed.json")
        self.assertEqual(code, 2)
        self.assertIn("bench_malformed.json", err)
        self.assertIn("malformed JSON", err)

    def test_missing_file_and_wrong_shape(self):
        code, _, err = run("--vs-naive", "no_such_file.json")
        self.assertEqual(code, 2)
        self.assertIn("no_such_file.json", err)
        code, _, err = run("--vs-naive", os.path.join(DATA, "..", "CMakeLists.txt"))
        self.assertEqual(code, 2)
        self.assertIn("CMakeLists.txt", err)

    def test_wrong_number_of_files(self):
        self.assertEqual(run("bench_baseline.json")[0], 2)
        self.assertEqual(run("--vs-naive", "bench_baseline.json", "bench_candidate.json")[0], 2)

    def test_help(self):
        code, out, _ = run("--help")
        self.assertEqual(code, 0)
        self.assertIn("--vs-naive", out)
        self.assertIn("median", out)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=1)
