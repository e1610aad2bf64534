#!/usr/bin/env python3
"""Where a sweep's instructions go, per run and controller (docs/performance.md, session 7).

For each controller of a sweep spec, runs a small sweep of that controller alone (N samples,
one thread) under callgrind and splits the simulator's inclusive instruction count into:
the sample's tabulated inputs (`Schedule::build`: wind, friction level, and — once per
process — the rear-arm plan), the controller's steps, the general plant step (steps with a
stick/slip event or a hard stop, and slipping steps the fast path hands over), and the rest
(the fast plant step, the sensor, the run loop's statistics). Instructions, not seconds, so
the figures do not move with the machine's load.

    cargo build --release -p antisway
    python3 tools/sweep_budget.py target/release/antisway sweeps/perf.toml 6

Needs valgrind. Each controller runs alone through `antisway sweep`'s `--samples` and
`--controller` overrides of the spec.
"""
import os
import re
import subprocess
import sys
import tempfile


def inclusive(profile: str) -> dict:
    """Inclusive instructions per function name (the largest of its entries)."""
    out = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", profile],
        capture_output=True, text=True, check=True,
    ).stdout
    cost = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([ \d.]+%\)  (?:\S*?:)?(\S.*?)(?: \[.*\])?$", line)
        if not m:
            continue
        n = int(m.group(1).replace(",", ""))
        name = m.group(2)
        cost[name] = max(cost.get(name, 0), n)
    return cost


def pick(cost: dict, pattern: str) -> int:
    """Sum of the functions whose names match (each counted once)."""
    return sum(n for name, n in cost.items() if re.search(pattern, name))


def main() -> None:
    if len(sys.argv) != 4:
        sys.exit("usage: sweep_budget.py ANTISWAY_BINARY SPEC.toml SAMPLES")
    binary, spec_path, samples = sys.argv[1], sys.argv[2], int(sys.argv[3])
    text = open(spec_path).read()
    controllers = re.search(r"^controllers\s*=\s*\[(.*)\]", text, re.M).group(1)
    names = re.findall(r'"([^"]+)"', controllers)
    spec_dir = os.path.dirname(os.path.abspath(spec_path))
    print(f"M instructions per run, {samples} samples of {spec_path}, one thread:")
    print("  run: the simulator's whole run; plan: the rear-arm plan's table (built once per process,")
    print("  so over a big sweep ≈ 0 per run); inputs: the sample's wind and friction tables (built")
    print("  once per sample, shared by its controllers); ctrl: the controller's steps; general:")
    print("  the general plant step; rest: the fast plant step, sensor and run loop.")
    print(f"{'controller':<28} {'run':>7} {'plan':>7} {'inputs':>7} {'ctrl':>7} {'general':>7} {'rest':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            # A spec's entry is relative to the spec; on the command line, to the current
            # directory: a file of the spec's directory goes as an absolute path.
            entry = os.path.join(spec_dir, name)
            entry = entry if os.path.isfile(entry) else name
            profile = os.path.join(tmp, "cg.out")
            subprocess.run(
                ["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile}",
                 binary, "sweep", spec_path, "--samples", str(samples), "--controller", entry,
                 "--out", os.path.join(tmp, "out"), "--quiet", "--jobs", "1"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
            )
            c = inclusive(profile)
            # (Names before and after the simulator's module split of session 7.)
            run = pick(c, r"^antisway_sim::sim::(run::)?run_with$")
            plan = pick(c, r"^antisway_sim::plan::Trajectory::table$")
            inputs = pick(c, r"^antisway_sim::sim::(schedule::)?Schedule::build$") - plan
            ctrl = pick(c, r"^<.* as antisway_control::Controller>::step$")
            general = pick(
                c, r"^antisway_sim::sim::(Model|events::<impl antisway_sim::sim::Model>)::plant_step_fma$"
            )
            rest = run - plan - inputs - ctrl - general
            cells = [x / samples / 1e6 for x in (run, plan, inputs, ctrl, general, rest)]
            print(f"{name:<28} " + " ".join(f"{x:7.2f}" for x in cells))


if __name__ == "__main__":
    main()
