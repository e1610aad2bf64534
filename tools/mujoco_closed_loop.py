#!/usr/bin/env python3
"""An antisway controller closing the loop around MuJoCo's swing, compared with antisway's own run.

antisway simulated a crossing with a controller (`antisway simulate SCENARIO --controller FILE
--out RUN`). This script runs the same crossing with MuJoCo as the plant (the model `antisway
mjcf SCENARIO` wrote) and the same controller, built from the same TOML file through the C ABI
(crates/antisway-ffi/python/antisway_ctl.py, the shared library of `cargo build -p
antisway-ffi`): every 1 ms it reads MuJoCo's body offset δ, forms dδ/dt as antisway's upper
computer does (a difference through a first-order filter), steps the controller, and moves the
forearm pitch joint as antisway's servo model does (a first-order speed lag within the speed and
angle limits) by a computed-torque servo; the rear arm follows the run's θ5(t) and the run's wind
acts at the model's `wind_point`. Then it compares MuJoCo's closed-loop δ(t) with antisway's.

    antisway mjcf paper-tail --out out/mj/tail.xml
    antisway simulate paper-tail --controller controllers/paper_pid.toml --out out/mj/tail-pid
    cargo build -p antisway-ffi
    python3 tools/mujoco_closed_loop.py out/mj/tail.xml out/mj/tail-pid controllers/paper_pid.toml \\
        --lib target/debug/libantisway_ffi.so [--json FILE]

Needs `pip install mujoco numpy`. The run's scenario (RUN/summary.json) must have one plant step
per control period and an angle sensor without quantisation or latency; a noisy or biased one is
replayed as the error antisway's sensor made at each instant (run.csv's measured − true δ) added
to MuJoCo's δ.
"""
import argparse
import csv
import json
import math
import os
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "crates", "antisway-ffi", "python"))
from antisway_ctl import Controller  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mujoco_common import JointServo, apply_wind, hermite  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mjcf")
    ap.add_argument("run_dir", help="the output directory of `antisway simulate` (run.csv, summary.json)")
    ap.add_argument("controller", help="the controller TOML file the run used")
    ap.add_argument("--lib", help="libantisway_ffi.so (default: $ANTISWAY_FFI_LIB)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--kp", type=float, default=4.0e4, help="joint servo stiffness (N·m/rad)")
    a = ap.parse_args()

    summary = json.load(open(os.path.join(a.run_dir, "summary.json")))
    sc = summary["scenario"]
    sensor, servo = sc["sensor"], sc["servo"]
    if any(sensor[k] != 0.0 for k in ("quantisation", "latency")):
        sys.exit("error: the run's angle sensor quantises or delays; this script models noise "
                 "and bias only")
    if sc["integration"]["substeps"] != 1:
        sys.exit("error: the run has integration.substeps ≠ 1")
    period = 1.0 / sc["integration"]["control_rate"]
    rows = list(csv.DictReader(open(os.path.join(a.run_dir, "run.csv"), newline="")))
    col = lambda k: np.array([float(r[k]) for r in rows])
    t, ours, rear, wind = col("time_s"), col("body_offset_m"), col("rear_pitch_rad"), col("wind_force_n")
    # A noisy or biased sensor: the controller sees MuJoCo's δ plus the error antisway's sensor
    # made at that instant (the same draws; additive to first order in the error).
    sensor_error = col("measured_offset_m") - ours
    rear_rate = np.gradient(rear, period)

    limits = (servo["max_speed"], servo["min_angle"], servo["max_angle"])
    ctl = Controller(open(a.controller).read(), period, limits, library=a.lib)

    m = mujoco.MjModel.from_xml_path(a.mjcf)
    d = mujoco.MjData(m)
    h = m.opt.timestep
    substeps = int(round(period / h))
    if abs(substeps * h - period) > 1e-12:
        sys.exit(f"error: the MJCF timestep {h} s does not divide the control period {period} s")
    names = ("swing", "forearm_pitch", "rear_pitch")
    qadr = {n: int(m.joint(n).qposadr[0]) for n in names}
    vadr = {n: int(m.joint(n).dofadr[0]) for n in names}
    box = m.body("control_box").id
    wind_site = m.site("wind_point").id if np.any(wind != 0.0) else None

    joint_servo = JointServo(mujoco, m, d, [(qadr[n], vadr[n]) for n in ("forearm_pitch", "rear_pitch")],
                             a.kp)
    rear_refs = hermite(rear, rear_rate, substeps, period)

    tau = servo["time_constant"]
    theta1, rate1 = 0.0, 0.0  # the servo model's forearm joint (antisway starts it at rest, θ1 = 0)
    d.qpos[qadr["rear_pitch"]] = rear[0]
    mujoco.mj_forward(m, d)
    gain = period / (sensor["rate_filter_time"] + period)
    prev, rate_est = None, 0.0
    offsets, faults = [], 0
    # The lag's factors at each substep's offset u0 into the period, the same every period.
    lag_table = []
    for s in range(substeps):
        u0 = s * h
        e = math.exp(-u0 / tau) if tau > 0 else 0.0
        lag_table.append((u0, e, tau * (1.0 - e)))
    min_angle, max_angle = servo["min_angle"], servo["max_angle"]
    applied, box_pos = d.qfrc_applied, d.xpos[box]
    for k in range(len(t)):
        true_delta = -box_pos[1]
        offsets.append(true_delta)
        if k + 1 == len(t):
            break
        delta = true_delta + sensor_error[k]
        # The upper computer's δ̇: a difference through a first-order filter (antisway's).
        if prev is not None:
            rate_est = rate_est + gain * ((delta - prev) / period - rate_est)
        prev = delta
        speed, fault = ctl.step(t[k], period, delta, rate_est, theta1, (rear[k], rear_rate[k]))
        faults += fault is not None
        # The servo (antisway's model): the commanded speed within ±max_speed, held at a stop.
        target = max(-servo["max_speed"], min(servo["max_speed"], speed))
        if (theta1 >= servo["max_angle"] and target > 0) or (theta1 <= servo["min_angle"] and target < 0):
            target = 0.0
        for (u0, e, lag), rear_ref in zip(lag_table, rear_refs[k]):
            mujoco.mj_step1(m, d)
            applied[:] = 0.0
            if wind_site is not None:
                apply_wind(mujoco, m, d, wind[k], wind_site, box)
            # θ1, θ̇1, θ̈1 of the first-order lag at u0 into the period.
            q1 = theta1 + rate1 * lag + target * (u0 - lag)
            v1 = rate1 * e + target * (1.0 - e)
            a1 = (target - rate1) * e / tau if tau > 0 else 0.0
            q1 = min(max(q1, min_angle), max_angle)
            joint_servo.apply([(q1, v1, a1), rear_ref])
            mujoco.mj_step2(m, d)
        e = math.exp(-period / tau) if tau > 0 else 0.0
        lag = tau * (1.0 - e)
        theta1 = min(max(theta1 + rate1 * lag + target * (period - lag), servo["min_angle"]), servo["max_angle"])
        rate1 = rate1 * e + target * (1.0 - e)
    mj = np.array(offsets)
    diff = mj - ours
    out = {
        "controller": a.controller,
        "samples": int(len(t)),
        "peak_offset_mm": {"antisway": float(np.max(np.abs(ours)) * 1e3),
                           "mujoco_closed_loop": float(np.max(np.abs(mj)) * 1e3)},
        "std_offset_mm": {"antisway": float(np.std(ours) * 1e3),
                          "mujoco_closed_loop": float(np.std(mj) * 1e3)},
        "max_abs_difference_mm": float(np.max(np.abs(diff)) * 1e3),
        "rms_difference_mm": float(np.sqrt(np.mean(diff**2)) * 1e3),
        "controller_faults": faults,
        "worst_joint_tracking_error_rad": float(joint_servo.worst),
        "mujoco_version": mujoco.__version__,
    }
    print(json.dumps(out, indent=2))
    if a.json:
        json.dump(out, open(a.json, "w"), indent=2)


if __name__ == "__main__":
    main()
