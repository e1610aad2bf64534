#!/usr/bin/env python3
"""Wall time per crossing of `one_crossing` binaries, robust to a noisy machine.

Used for docs/performance.md (session 4): for each case, five rounds; in each round every
binary runs N crossings in one process (rounds interleave the binaries, so a slow minute hits
all of them); the minimum over the rounds, divided by N, is reported in ms.

    cargo build --release -p antisway-sim --example one_crossing
    cp target/release/examples/one_crossing /tmp/after   # and a build of the other commit as /tmp/before
    python3 tools/time_crossings.py 300 /tmp/before /tmp/after
"""
import os
import subprocess
import sys
import time

CASES = (["paper-calm"], ["paper-tail"], ["paper-tail", "pid"])
ROUNDS = 5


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
