#!/usr/bin/env python3
"""One controller's runs in two sweeps over the same samples, side by side.

Used for docs/robustness.md ("How much sensor noise each controller tolerates"): the worst runs
of sweep A by peak |δ|, with the same samples' peak and breakaway count (`slip_events`) in
sweep B and the parameters that set them, and each sweep's median breakaway count. Both
directories must hold a `samples.csv` written by `antisway sweep` over the same samples (for
example the same spec with one parameter changed by `--set`).

    python3 tools/compare_sweeps.py /tmp/sweep-noise-0.0 /tmp/sweep-noise-0.0001 tuned/tuned_fuzzy_pid.toml 8
"""
import csv
import statistics
import sys


def runs(directory, controller):
    with open(f"{directory}/samples.csv") as f:
        return {r["sample"]: r for r in csv.DictReader(f) if r["controller"] == controller}


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit(__doc__)
    a_dir, b_dir, controller = sys.argv[1:4]
    n = int(sys.argv[4]) if len(sys.argv) == 5 else 8
    a, b = runs(a_dir, controller), runs(b_dir, controller)
    if not a or a.keys() != b.keys():
        sys.exit(f"{controller}: the two sweeps do not hold the same samples of this controller")
    shown = ["wind_side", "wind_speed", "static_friction_torque"]
    print(f"{controller}: the {n} worst runs of {a_dir} by peak |δ|, and the same samples in {b_dir}")
    print(f"{'sample':>6} {'peak A mm':>10} {'peak B mm':>10} {'slips A':>8} {'slips B':>8}  " + "  ".join(shown))
    worst = sorted(a.values(), key=lambda r: -float(r["peak_offset_mm"]))[:n]
    for r in worst:
        rb = b[r["sample"]]
        params = "  ".join(r.get(p, "-") for p in shown)
        print(f"{r['sample']:>6} {float(r['peak_offset_mm']):10.3f} {float(rb['peak_offset_mm']):10.3f} "
              f"{r['slip_events']:>8} {rb['slip_events']:>8}  {params}")
    med = lambda d: statistics.median(float(r["slip_events"]) for r in d.values())
    print(f"median slip_events over all {len(a)} runs: A {med(a):g}, B {med(b):g}")


if __name__ == "__main__":
    main()
