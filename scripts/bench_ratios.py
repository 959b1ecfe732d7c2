#!/usr/bin/env python3
"""Prints ours / reference time ratios from a Google Benchmark JSON file.

Pairs are benchmarks named BM_<Step>Ours and BM_<Step><Reference> (Open3d,
OpenCv...), compared on their median real time, so both come from the same
run. Usage: bench_ratios.py results.json
"""
import json
import re
import sys


def main(path):
    with open(path) as f:
        runs = json.load(f)["benchmarks"]
    median = {}
    for r in runs:
        if r.get("aggregate_name", "median") != "median":
            continue
        name = r["run_name"].split("/")[0]
        median[name] = r["real_time"]
    for name, ours in sorted(median.items()):
        m = re.fullmatch(r"(BM_\w+?)Ours", name)
        if not m:
            continue
        for other, theirs in sorted(median.items()):
            if other != name and other.startswith(m.group(1)) and \
                    not other.endswith("Ours"):
                print(f"  {m.group(1)[3:]:<24} ours {ours:9.2f}  "
                      f"{other[len(m.group(1)):]:<8} {theirs:9.2f}  "
                      f"ratio {ours / theirs:5.2f}x")


if __name__ == "__main__":
    main(sys.argv[1])
