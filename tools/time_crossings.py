#!/usr/bin/env python3
"""Wall time per crossing of `one_crossing` binaries, robust to a noisy machine.

Used for docs/performance.md (sessions 4 and 7): for each case, ROUNDS rounds (seven unless
the environment variable ROUNDS says otherwise); in each round every binary runs N crossings in
one process (rounds interleave the binaries, so a slow minute hits all of them); the minimum
over the rounds, divided by N, is reported in ms. The cases: the three paper crossings of the
benchmark and the two noisy-sensor crossings that stand for a sweep's (see examples/one_crossing.rs),
unless the environment variable CASES names others.

    cargo build --release -p antisway-sim --example one_crossing
    cp target/release/examples/one_crossing /tmp/after   # and a build of the other commit as /tmp/before
    python3 tools/time_crossings.py 200 /tmp/before /tmp/after
"""
import os
import subprocess
import sys
import time

CASES = (
    ["paper-calm"],
    ["paper-tail"],
    ["paper-tail", "pid"],
    ["paper-calm+noisy", "pid"],
    ["paper-calm+noisy", "fuzzy-pid-table"],
)
ROUNDS = int(os.environ.get("ROUNDS", "7"))
# CASES="paper-tail pid;paper-tail pid-delayed" runs those cases instead (scenario, then the
# controller if any; cases separated by ';').
if os.environ.get("CASES"):
    CASES = tuple(c.split() for c in os.environ["CASES"].split(";") if c.strip())


def main() -> None:
    if len(sys.argv) < 3:
        sys.exit("usage: time_crossings.py N BINARY [BINARY ...]")
    n = sys.argv[1]
    bins = sys.argv[2:]
    for case in CASES:
        best = {b: float("inf") for b in bins}
        for _ in range(ROUNDS):
            for b in bins:
                t = time.perf_counter()
                subprocess.run([b, case[0], n] + case[1:], stdout=subprocess.DEVNULL, check=True)
                best[b] = min(best[b], (time.perf_counter() - t) / int(n) * 1e3)
        cells = "  ".join(f"{os.path.basename(b)} {best[b]:.3f} ms" for b in bins)
        print(f"{' '.join(case)}: {cells}")


if __name__ == "__main__":
    main()
