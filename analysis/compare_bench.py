#!/usr/bin/env python3
"""Compare Google Benchmark JSON outputs (python3 standard library only).

Two modes:

  compare_bench.py BASELINE.json CANDIDATE.json [--threshold 0.05] [--metric cpu_time]
      Every benchmark present in both files: both medians, the ratio candidate / baseline
      (< 1 = the candidate is faster) and a flag when the change is beyond the threshold.

  compare_bench.py --vs-naive FILE.json
      One file: every kernel against `naive` for the same benchmark arguments, as the ratio
      naive / kernel (the benchmarks' x_naive: > 1 = faster than naive). The kernel is the
      name component that differs from a naive benchmark's, e.g. kernel/fast/count/mask:65/...
      against kernel/naive/count/mask:65/... (bench/kernels), or BM_Pipeline/<kernel>/args;
      with --kernel-from label it is the benchmark's label instead (benchmarks of one name told
      apart by their labels). Where the file has no naive
      run for those arguments (bench/kernels skips the slowest ones) the in-run x_naive counter
      is shown, marked "counter".

Medians: with --benchmark_repetitions the "median" aggregate is used when present, else the
median over the repetitions; a single run is its own median. Times are shown in ms.

Exit status: 0 done; 1 with --fail-on-slower when some benchmark got slower beyond the
threshold; 2 for an unreadable or malformed file (the message names it) or bad arguments.
"""

import argparse
import json
import math
import re
import statistics
import sys

UNIT_TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
AGGREGATE_SUFFIXES = ("_mean", "_median", "_stddev", "_cv")


class InputError(Exception):
    """A file that cannot be used, with its name in the message."""


def load_runs(path, metric):
    """Returns {run_name: Run} for one Google Benchmark JSON file."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}")
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: malformed JSON: {e}")
    if not isinstance(doc, dict) or not isinstance(doc.get("benchmarks"), list):
        raise InputError(f"{path}: not Google Benchmark JSON (no \"benchmarks\" list; "
                         "write it with --benchmark_format=json or --benchmark_out=FILE)")
    runs, errored = {}, []
    for index, entry in enumerate(doc["benchmarks"]):
        where = f"{path}: benchmarks[{index}]"
        if not isinstance(entry, dict) or not isinstance(entry.get("name"), str):
            raise InputError(f"{where}: entry without a \"name\"")
        if entry.get("error_occurred"):
            errored.append(entry["name"])  # no time to compare
            continue
        name = entry["name"]
        aggregate = entry.get("aggregate_name")
        if entry.get("run_type") == "aggregate" or aggregate:
            run_name = entry.get("run_name") or strip_aggregate_suffix(name)
        else:
            run_name = entry.get("run_name", name)
        if metric not in entry or not isinstance(entry[metric], (int, float)):
            raise InputError(f"{where} ({name}): no numeric \"{metric}\"")
        unit = entry.get("time_unit", "ns")
        if unit not in UNIT_TO_MS:
            raise InputError(f"{where} ({name}): unknown time_unit \"{unit}\"")
        # Benchmarks told apart only by their label (SetLabel) stay apart.
        label = entry.get("label") if isinstance(entry.get("label"), str) and entry.get("label") else None
        key = run_name if label is None else f"{run_name} [{label}]"
        run = runs.setdefault(key, Run(run_name, label))
        if aggregate is None and entry.get("run_type") == "aggregate":
            aggregate = name[len(run_name) + 1:] if name.startswith(run_name + "_") else "unknown"
        if aggregate is not None:
            if aggregate == "median" and entry.get("aggregate_unit", "time") == "time":
                run.median_aggregate_ms = entry[metric] * UNIT_TO_MS[unit]
            continue
        run.repetitions_ms.append(entry[metric] * UNIT_TO_MS[unit])
        if isinstance(entry.get("x_naive"), (int, float)):
            run.x_naive_counters.append(float(entry["x_naive"]))
    runs = {k: r for k, r in runs.items() if r.median_ms() is not None}
    if errored:
        print(f"note: {path}: skipped benchmarks that reported an error: " + ", ".join(errored), file=sys.stderr)
    if not runs:
        raise InputError(f"{path}: contains no benchmark results")
    return runs


def strip_aggregate_suffix(name):
    for suffix in AGGREGATE_SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


class Run:
    """One benchmark (all its repetitions)."""

    def __init__(self, name, label):
        self.name = name
        self.label = label
        self.repetitions_ms = []
        self.median_aggregate_ms = None
        self.x_naive_counters = []

    def median_ms(self):
        if self.median_aggregate_ms is not None:
            return self.median_aggregate_ms
        if self.repetitions_ms:
            return statistics.median(self.repetitions_ms)
        return None

    def x_naive_counter(self):
        return statistics.median(self.x_naive_counters) if self.x_naive_counters else None


def fmt_ms(v):
    return "-" if v is None else f"{v:.4g}"


def print_table(header, rows):
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
    print(line(header))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r).rstrip())


def compare_two(args):
    base = load_runs(args.files[0], args.metric)
    cand = load_runs(args.files[1], args.metric)
    pattern = re.compile(args.filter) if args.filter else None
    names = [n for n in base if n in cand and (pattern is None or pattern.search(n))]
    rows, ratios, slower = [], [], 0
    for name in names:
        b, c = base[name].median_ms(), cand[name].median_ms()
        if b <= 0 or c <= 0:
            rows.append([name, fmt_ms(b), fmt_ms(c), "-", "zero time"])
            continue
        ratio = c / b
        ratios.append(ratio)
        flag = ""
        if ratio > 1 + args.threshold:
            flag = "SLOWER"
            slower += 1
        elif ratio < 1 / (1 + args.threshold):
            flag = "faster"
        rows.append([name, fmt_ms(b), fmt_ms(c), f"{ratio:.3f}", flag])
    print(f"baseline  {args.files[0]}\ncandidate {args.files[1]}\n"
          f"{args.metric}, medians in ms; ratio = candidate / baseline (< 1 = faster); "
          f"flagged beyond {args.threshold:.0%}\n")
    if rows:
        print_table(["benchmark", "baseline ms", "candidate ms", "ratio", "change"], rows)
    else:
        print("no benchmark in common")
    if ratios:
        geo = math.exp(sum(math.log(r) for r in ratios) / len(ratios))
        print(f"\n{len(ratios)} benchmarks compared, geometric mean ratio {geo:.3f}, "
              f"{slower} slower beyond the threshold")
    only_base = [n for n in base if n not in cand and (pattern is None or pattern.search(n))]
    only_cand = [n for n in cand if n not in base and (pattern is None or pattern.search(n))]
    for title, only in (("only in baseline", only_base), ("only in candidate", only_cand)):
        if only:
            print(f"{title}: " + ", ".join(only))
    return 1 if (args.fail_on_slower and slower) else 0


def split_kernel_by_name(runs, reference):
    """{name: (kernel, args key)} where the kernel is the component that matches a reference run."""
    reference_keys = set()
    for name in runs:
        parts = name.split("/")
        for i, p in enumerate(parts):
            if p == reference:
                reference_keys.add((i, tuple(parts[:i] + ["*"] + parts[i + 1:])))
    out = {}
    for name in runs:
        parts = name.split("/")
        for i, p in enumerate(parts):
            key = (i, tuple(parts[:i] + ["*"] + parts[i + 1:]))
            if p == reference or key in reference_keys:
                out[name] = (p, "/".join(key[1]))
                break
    return out


def compare_vs_naive(args):
    runs = load_runs(args.files[0], args.metric)
    pattern = re.compile(args.filter) if args.filter else None
    mode = args.kernel_from
    if mode == "auto":
        has_label = any(r.label == args.reference for r in runs.values())
        has_name = any(args.reference in n.split("/") for n in runs)
        mode = "label" if has_label and not has_name else "name"
    if mode == "label":
        split = {n: (r.label, r.name) for n, r in runs.items() if r.label}
    else:
        split = split_kernel_by_name(runs, args.reference)
        # Benchmarks without a naive twin still name their kernel when they carry the x_naive counter.
        for n, r in runs.items():
            if n not in split and r.x_naive_counter() is not None and len(n.split("/")) > 1:
                parts = n.split("/")
                split[n] = (parts[1], "/".join(parts[:1] + ["*"] + parts[2:]))
    groups = {}
    for name, (kernel, key) in split.items():
        if pattern is None or pattern.search(name):
            groups.setdefault(key, []).append((kernel, runs[name]))
    rows = []
    for key, members in groups.items():
        ref = next((r for k, r in members if k == args.reference), None)
        ref_ms = ref.median_ms() if ref else None
        for kernel, run in members:
            ms = run.median_ms()
            if ref_ms is not None and ms > 0:
                rows.append([key, kernel, fmt_ms(ms), f"{ref_ms / ms:.2f}", "same file"])
            elif run.x_naive_counter() is not None:
                rows.append([key, kernel, fmt_ms(ms), f"{run.x_naive_counter():.2f}", "counter"])
            else:
                rows.append([key, kernel, fmt_ms(ms), "-", "no naive run"])
    print(f"{args.files[0]}: {args.metric}, medians in ms; x {args.reference} = {args.reference} / kernel "
          f"(> 1 = faster); kernel taken from the {mode}\n")
    if rows:
        print_table(["benchmark (kernel = *)" if mode == "name" else "benchmark", "kernel", "median ms",
                     f"x {args.reference}", "ratio from"], rows)
    else:
        print(f"no benchmark names a kernel next to a {args.reference} run")
    unmatched = [n for n in runs if n not in split and (pattern is None or pattern.search(n))]
    if unmatched:
        print(f"\nnot matched to a kernel: " + ", ".join(unmatched))
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n", 2)[2],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", metavar="FILE.json",
                        help="BASELINE.json CANDIDATE.json, or one file with --vs-naive")
    parser.add_argument("--vs-naive", action="store_true",
                        help="one file: every kernel against naive for the same arguments")
    parser.add_argument("--reference", default="naive", help="reference kernel for --vs-naive (default naive)")
    parser.add_argument("--kernel-from", choices=["auto", "name", "label"], default="auto",
                        help="--vs-naive: where the kernel's name is (default auto: the name, "
                             "else the label)")
    parser.add_argument("--metric", choices=["cpu_time", "real_time"], default="cpu_time",
                        help="which time to compare (default cpu_time: what a thread spent, "
                             "steadier on a shared machine)")
    parser.add_argument("--threshold", type=float, default=0.05,
                        help="flag changes beyond this fraction (default 0.05 = 5%%)")
    parser.add_argument("--filter", help="only benchmarks whose name matches this regular expression")
    parser.add_argument("--fail-on-slower", action="store_true",
                        help="exit 1 when a benchmark is slower beyond the threshold")
    args = parser.parse_args(argv)
    if args.vs_naive and len(args.files) != 1:
        parser.error("--vs-naive takes exactly one file")
    if not args.vs_naive and len(args.files) != 2:
        parser.error("give BASELINE.json CANDIDATE.json (or one file with --vs-naive)")
    if not (args.threshold >= 0):
        parser.error("--threshold must be a non-negative fraction")
    if args.filter:
        try:
            re.compile(args.filter)
        except re.error as e:
            parser.error(f"--filter: bad regular expression: {e}")
    try:
        return compare_vs_naive(args) if args.vs_naive else compare_two(args)
    except InputError as e:
        print(f"compare_bench.py: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
