#!/usr/bin/env python3
"""Peak |δ| of a sweep's runs grouped by the value of one sampled parameter (a `choice`).

Used for docs/analysis.md ("Sensor latency: the delay margins, checked by a sweep"): for each
controller and each value the parameter took, the number of runs and the p50 / p99 / max of
peak |δ| (mm), by nearest rank. (`antisway sweep`'s table interpolates between order statistics,
Hyndman–Fan type 7, so over one group the two can differ by up to one gap between neighbouring
runs; the docs' table was made with this script as it is.)

    python3 tools/by_parameter.py out/sweep-latency sensor.latency
"""
import collections
import csv
import math
import sys


def percentile(sorted_values, q):
    """Nearest rank: the smallest value with at least q of the runs at or below it."""
    k = max(1, math.ceil(q * len(sorted_values)))
    return sorted_values[k - 1]


def order_key(value):
    """Numbers in numeric order, before any text value."""
    try:
        return (0, float(value), "")
    except ValueError:
        return (1, 0.0, value)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    directory, parameter = sys.argv[1:3]
    groups = collections.defaultdict(list)
    order = []
    with open(f"{directory}/samples.csv") as f:
        rows = csv.DictReader(f)
        if parameter not in rows.fieldnames:
            sys.exit(f"{directory}/samples.csv has no column `{parameter}`")
        for r in rows:
            key = (r["controller"], r[parameter])
            if r["controller"] not in order:
                order.append(r["controller"])
            groups[key].append(float(r["peak_offset_mm"]))
    values = sorted({v for (_, v) in groups}, key=order_key)
    print(f"| controller | {parameter} | runs | p50 mm | p99 mm | max mm |")
    print("|---|---|---:|---:|---:|---:|")
    for c in order:
        for v in values:
            peaks = sorted(groups.get((c, v), []))
            if peaks:
                print(
                    f"| {c} | {v} | {len(peaks)} | {percentile(peaks, 0.5):.3f} | "
                    f"{percentile(peaks, 0.99):.3f} | {peaks[-1]:.3f} |"
                )


if __name__ == "__main__":
    main()
