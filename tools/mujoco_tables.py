#!/usr/bin/env python3
"""The two MuJoCo tables of docs/simulator.md ("Cross-check with MuJoCo"), regenerated.

Runs `antisway mjcf` and `antisway simulate` for every row, then tools/mujoco_crosscheck.py (the
replay table) and tools/mujoco_closed_loop.py (the closed-loop table), and prints both tables in
Markdown, as the doc has them.

    cargo build --release -p antisway && cargo build -p antisway-ffi
    python3 tools/mujoco_tables.py target/release/antisway target/debug/libantisway_ffi.so out/mj

With `--json FILE` it also writes every row's figures (the scripts' JSON, with the row's label,
scenario and arguments) to FILE, for crates/antisway/tests/mujoco_crosscheck.rs.

Every row runs in its own processes, `--jobs` (default: all cores) at a time. Needs
`pip install mujoco numpy`; 8–10 s of CPU per row (docs/performance.md, session 27).
"""
import argparse
import json
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
NOISY = ["--set", "sensor.noise_std=0.0005", "--set", "sensor.bias=0.0003"]

# (row label, scenario, simulate's extra arguments, MuJoCo friction time constant or None)
REPLAY = [
    ("paper-calm, none", "paper-calm", [], 0.02, "0.02 s (MuJoCo's default)"),
    ("paper-calm, none", "paper-calm", [], 0.005, "0.005 s"),
    ("paper-calm, none", "paper-calm", [], None, "0.001 s (exported)"),
    ("paper-tail, none (10 N tailwind 15–25 s)", "paper-tail", [], None, "0.001 s"),
    ("paper-head, none (10 N headwind)", "paper-head", [], None, "0.001 s"),
    ("paper-calm, paper's PID (θ1 moving)", "paper-calm", ["--controller", "pid"], None, "0.001 s"),
    ("paper-calm, feedforward fuzzy PID", "paper-calm",
     ["--controller", "feedforward-fuzzy-pid"], None, "0.001 s"),
    ("paper-tail, paper's PID", "paper-tail", ["--controller", "pid"], None, "0.001 s"),
    ("paper-tail, paper's fuzzy PID (diverges, θ1 to its stop)", "paper-tail",
     ["--controller", "fuzzy-pid"], None, "0.001 s"),
    ("paper-prototype-calm, none (friction varies along the line)", "paper-prototype-calm", [],
     None, "0.001 s"),
    ("the same with `--set friction.variation=0`", "paper-prototype-calm",
     ["--set", "friction.variation=0"], None, "0.001 s"),
    ("paper-prototype-fans, `--set friction.variation=0` (the fans' 10.29 N profile)",
     "paper-prototype-fans", ["--set", "friction.variation=0"], None, "0.001 s"),
]

# (row label, controller file, simulate's extra arguments), all on paper-tail
CLOSED = [
    ("`controllers/paper_pid.toml`", "controllers/paper_pid.toml", []),
    ("`sweeps/tuned/margin_pid.toml`", "sweeps/tuned/margin_pid.toml", []),
    ("`controllers/feedforward_fuzzy_pid.toml`", "controllers/feedforward_fuzzy_pid.toml", []),
    ("`controllers/adrc.toml`", "controllers/adrc.toml", []),
    ("`controllers/paper_fuzzy_pid.toml` (diverges)", "controllers/paper_fuzzy_pid.toml", []),
    ("`controllers/paper_pid.toml`, noisy biased sensor (`--set sensor.noise_std=0.0005 --set "
     "sensor.bias=0.0003`)", "controllers/paper_pid.toml", NOISY),
    ("`controllers/adrc.toml`, the same sensor", "controllers/adrc.toml", NOISY),
]


def run(*args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("antisway", help="the antisway binary")
    ap.add_argument("lib", help="libantisway_ffi.so")
    ap.add_argument("out", help="directory for the models and runs")
    ap.add_argument("--json", help="also write every row's figures to this JSON file")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="rows run at once (default: the machine's cores)")
    a = ap.parse_args()
    antisway, lib, out = a.antisway, a.lib, a.out
    os.makedirs(out, exist_ok=True)
    models = {}
    rows = {"replay": [], "closed_loop": []}

    def model(scenario):
        if scenario not in models:
            models[scenario] = os.path.join(out, f"{scenario}.xml")
            run(antisway, "mjcf", scenario, "--out", models[scenario])
        return models[scenario]

    def simulate(scenario, extra, tag):
        d = os.path.join(out, tag)
        run(antisway, "simulate", scenario, *extra, "--out", d)
        return d

    # Every row is an independent pair of processes: run them on all cores, print in order.
    for scenario in {r[1] for r in REPLAY} | {"paper-tail"}:
        model(scenario)

    def replay(i):
        label, scenario, extra, tc, _ = REPLAY[i]
        d = simulate(scenario, extra, f"replay-{i}")
        cmd = [sys.executable, os.path.join(HERE, "mujoco_crosscheck.py"), model(scenario),
               os.path.join(d, "run.csv")]
        if tc is not None:
            cmd += ["--friction-time-constant", str(tc)]
        return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)

    def closed_loop(i):
        _, file, extra = CLOSED[i]
        d = simulate("paper-tail", ["--controller", file, *extra], f"closed-{i}")
        cmd = [sys.executable, os.path.join(HERE, "mujoco_closed_loop.py"), model("paper-tail"), d,
               file, "--lib", lib]
        return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)

    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        replays = [pool.submit(replay, i) for i in range(len(REPLAY))]
        closed = [pool.submit(closed_loop, i) for i in range(len(CLOSED))]
        replays = [f.result() for f in replays]
        closed = [f.result() for f in closed]

    print("| run (scenario, controller) | MuJoCo friction time constant | peak \\|δ\\| antisway (mm) "
          "| peak \\|δ\\| MuJoCo (mm) | largest \\|Δδ\\| (mm) | RMS Δδ (mm) | final δ antisway / MuJoCo (mm) "
          "| joints' worst tracking (rad) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for (label, scenario, extra, tc, tc_label), j in zip(REPLAY, replays):
        rows["replay"].append({"label": label, "scenario": scenario, "simulate_args": extra,
                               "friction_time_constant_s": tc, "figures": j})
        fin = j["final_offset_mm"]
        # The doc's minus sign in the final offsets.
        signed = lambda x: f"{x:.3f}".replace("-", "−")
        print(f"| {label} | {tc_label} | {j['peak_offset_mm']['antisway']:.3f} | "
              f"{j['peak_offset_mm']['mujoco']:.3f} | {j['max_abs_difference_mm']:.3f} | "
              f"{j['rms_difference_mm']:.4f} | {signed(fin['antisway'])} / {signed(fin['mujoco'])} | "
              f"{j['worst_joint_tracking_error_rad']:.1e} |")
    print()
    print("| controller | peak \\|δ\\| antisway (mm) | peak \\|δ\\| MuJoCo closed loop (mm) | std δ antisway "
          "(mm) | std δ MuJoCo (mm) | largest \\|Δδ\\| (mm) | RMS Δδ (mm) | joints' worst tracking (rad) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for (label, file, extra), j in zip(CLOSED, closed):
        rows["closed_loop"].append({"label": label, "scenario": "paper-tail", "controller": file,
                                    "simulate_args": extra, "figures": j})
        p, s = j["peak_offset_mm"], j["std_offset_mm"]
        print(f"| {label} | {p['antisway']:.3f} | {p['mujoco_closed_loop']:.3f} | "
              f"{s['antisway']:.4f} | {s['mujoco_closed_loop']:.4f} | {j['max_abs_difference_mm']:.4f} | "
              f"{j['rms_difference_mm']:.5f} | {j['worst_joint_tracking_error_rad']:.1e} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
