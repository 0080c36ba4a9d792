#!/usr/bin/env python3
"""Markdown tables for kernels/README.md from fge_kernels_bench JSON (medians of repetitions).

usage: readme_table.py kernels.json [more.json ...]
Each cell: median CPU time per call in ms, and in brackets the ratio to naive measured in the
same process (x_naive; naive on a sub-ROI scaled by area where marked in the JSON).
"""
import json
import re
import sys
from collections import OrderedDict

data = {"benchmarks": [b for path in sys.argv[1:] for b in json.load(open(path))["benchmarks"]]}
rows = OrderedDict()  # (mode, config) -> {kernel: (ms, x)}
naive = {}
kernels = []
for b in data["benchmarks"]:
    if b.get("aggregate_name", "median") != "median" or not b["name"].startswith("kernel/"):
        continue
    name = b["run_name"] if "run_name" in b else re.sub(r"_median$", "", b["name"])
    parts = name.split("/")
    kernel, mode, config = parts[1], parts[2], "/".join(p for p in parts[3:] if p != "real_time")
    if "threads:" in config:
        kernel += " (2 threads, wall)"
        config = config.replace("/threads:2", "")
    if kernel not in kernels:
        kernels.append(kernel)
    ms = b["cpu_time"] if "wall" not in kernel else b["real_time"]
    rows.setdefault((mode, config), {})[kernel] = (ms, b.get("x_naive", 0.0))
    if kernel == "fast":
        naive[(mode, config)] = ms * b.get("x_naive", 0.0)

for mode in ("contact", "vacuum", "count"):
    cols = [k for k in kernels if any(k in v for (m, c), v in rows.items() if m == mode)]
    print(f"\n**{mode}**" + {"contact": " (decisions count >= 1)", "vacuum": " (decisions count >= area)",
                            "count": " (integer counts)"}[mode] + "\n")
    print("| configuration | naive (ms, est.) | " + " | ".join(cols) + " |")
    print("|---|---:|" + "---:|" * len(cols))
    for (m, config), v in rows.items():
        if m != mode:
            continue
        n = naive.get((m, config)) or naive.get(("contact", config)) or naive.get(("count", config))
        cells = []
        for k in cols:
            if k in v:
                ms, x = v[k]
                cells.append(f"{ms:.3g} ({x:,.0f}x)" if x >= 10 else f"{ms:.3g} ({x:.2g}x)")
            else:
                cells.append("")
        print(f"| {config} | {n:,.0f} | " + " | ".join(cells) + " |" if n else f"| {config} | | " + " | ".join(cells) + " |")

print("\n**FFT backends** (one forward r2c + one inverse c2r, double, median CPU ms)\n")
print("| size | FFTW 3 (FFTW_ESTIMATE) | cv::dft |")
print("|---|---:|---:|")
fb = {}
for b in data["benchmarks"]:
    if b["name"].startswith("fft_backend/") and b.get("aggregate_name") == "median":
        _, lib, w, h = b["run_name"].split("/")
        fb.setdefault(f"{w}x{h}", {})[lib] = b["cpu_time"]
for size, v in fb.items():
    print(f"| {size} | {v.get('fftw', 0):.3g} | {v.get('opencv', 0):.3g} |")
