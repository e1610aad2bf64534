#!/usr/bin/env python3
"""The swing of an antisway run replayed in MuJoCo (an independent physics engine).

antisway writes the scenario's robot, friction and damping as MJCF (`antisway mjcf`) and a run's
joint motion and body offset (`antisway simulate`'s run.csv). This script drives the MJCF model's
two pitch joints along the run's θ1(t) and θ5(t) (a computed-torque servo: MuJoCo has no
prescribed motion), lets MuJoCo integrate the swing about the line with its own dry friction
(`frictionloss`) and damping, and compares MuJoCo's body offset δ = −y of the control box with
antisway's, at every control instant of run.csv.

    antisway mjcf paper-calm --out out/mj/robot.xml
    antisway simulate paper-calm --out out/mj/run
    python3 tools/mujoco_crosscheck.py out/mj/robot.xml out/mj/run/run.csv [--json FILE]

Needs `pip install mujoco numpy`. Prints (and with --json writes) the peak |δ| of both and their
largest and RMS difference in mm, and how closely the servo followed the joints. The run's wind
(run.csv's wind_force_n) is applied as a horizontal force at the model's site `wind_point`, held
over each control period. What is not in MuJoCo's model: antisway's distinction of static and
kinetic friction (MuJoCo has one level; the paper's scenarios have both at 1 N·m) and a friction
level that varies along the line.
"""
import argparse
import csv
import json
import sys

import os

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mujoco_common import JointServo, apply_wind, hermite  # noqa: E402


def read_run(path):
    cols = {"time_s": [], "body_offset_m": [], "forearm_pitch_rad": [], "rear_pitch_rad": [],
            "wind_force_n": []}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for k in cols:
                cols[k].append(float(row[k]))
    return {k: np.array(v) for k, v in cols.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mjcf")
    ap.add_argument("run_csv")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--kp", type=float, default=4.0e4, help="servo stiffness (N·m/rad)")
    ap.add_argument("--friction-time-constant", type=float,
                    help="replace the model's solreffriction time constant (s; MuJoCo's default 0.02)")
    a = ap.parse_args()

    run = read_run(a.run_csv)
    windy = bool(np.any(run["wind_force_n"] != 0.0))
    t = run["time_s"]
    period = t[1] - t[0]
    xml = open(a.mjcf).read()
    if a.friction_time_constant is not None:
        import re
        xml, n = re.subn(r'solreffriction="[^"]*"',
                         f'solreffriction="{a.friction_time_constant} 1"', xml)
        if n != 1:
            sys.exit("error: the MJCF has no single solreffriction to replace")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    h = m.opt.timestep
    substeps = int(round(period / h))
    if abs(substeps * h - period) > 1e-12:
        sys.exit(f"error: the MJCF timestep {h} s does not divide the run's period {period} s")
    joint = {n: m.joint(n) for n in ("swing", "forearm_pitch", "rear_pitch")}
    qadr = {n: int(j.qposadr[0]) for n, j in joint.items()}
    vadr = {n: int(j.dofadr[0]) for n, j in joint.items()}
    box = m.body("control_box").id
    if windy:
        try:
            wind_site = m.site("wind_point").id
        except KeyError:
            sys.exit("error: the run has wind but the MJCF has no site wind_point "
                     "(write the model with `antisway mjcf` of the same scenario)")

    # The joints' reference motion between the control instants: a cubic through the samples
    # (np.gradient gives the rates), followed by a computed-torque servo.
    refs = {n: (run[c], np.gradient(run[c], period))
            for n, c in (("forearm_pitch", "forearm_pitch_rad"), ("rear_pitch", "rear_pitch_rad"))}
    driven = ("forearm_pitch", "rear_pitch")
    servo = JointServo(mujoco, m, d, [(qadr[n], vadr[n]) for n in driven], a.kp)
    tables = [hermite(*refs[n], substeps, period) for n in driven]

    # Start as antisway does: at rest, the joints at their first samples, no body tilt
    # (ψ = φ − θ1 = −θ1).
    d.qpos[qadr["forearm_pitch"]] = run["forearm_pitch_rad"][0]
    d.qpos[qadr["rear_pitch"]] = run["rear_pitch_rad"][0]
    d.qpos[qadr["swing"]] = -run["forearm_pitch_rad"][0]
    mujoco.mj_forward(m, d)
    offsets = [-d.xpos[box][1]]
    applied, box_pos = d.qfrc_applied, d.xpos[box]
    wind = run["wind_force_n"]
    for k, (forearm, rear) in enumerate(zip(*tables)):
        for joint_refs in zip(forearm, rear):
            mujoco.mj_step1(m, d)
            applied[:] = 0.0
            if windy:
                apply_wind(mujoco, m, d, wind[k], wind_site, box)
            servo.apply(joint_refs)
            mujoco.mj_step2(m, d)
        offsets.append(-box_pos[1])
    worst_track = servo.worst
    mj = np.array(offsets)
    ours = run["body_offset_m"]
    diff = mj - ours
    out = {
        "samples": int(len(t)),
        "peak_offset_mm": {"antisway": float(np.max(np.abs(ours)) * 1e3),
                           "mujoco": float(np.max(np.abs(mj)) * 1e3)},
        "max_abs_difference_mm": float(np.max(np.abs(diff)) * 1e3),
        "rms_difference_mm": float(np.sqrt(np.mean(diff**2)) * 1e3),
        "final_offset_mm": {"antisway": float(ours[-1] * 1e3), "mujoco": float(mj[-1] * 1e3)},
        "worst_joint_tracking_error_rad": float(worst_track),
        "mujoco_timestep_s": h,
        "mujoco_friction_time_constant_s": float(m.dof_solref[vadr["swing"]][0]),
        "mujoco_version": mujoco.__version__,
    }
    print(json.dumps(out, indent=2))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
