#!/usr/bin/env python3
"""Reference outputs of the paper's fuzzy-PID controller from pyfuzzylite and scikit-fuzzy.

Writes CSVs (e, ec, dKp, dKi, dKd) into crates/antisway-fuzzy/tests/data/ which the Rust tests
compare against (tests/reference.rs). Run from the repository root:

    python3 -m venv /tmp/pyref && /tmp/pyref/bin/pip install scikit-fuzzy pyfuzzylite
    /tmp/pyref/bin/python tools/fuzzy_reference.py

The controller is read from controllers/paper_fuzzy_pid*.fll by pyfuzzylite's own importer
(which also checks that our .fll writer produces files fuzzylite accepts). For scikit-fuzzy
the same sets are rebuilt from the numbers in that file.
"""
import csv
import os
import random
import sys
import time

import numpy as np
import fuzzylite as fl
import skfuzzy as fuzz
from skfuzzy import control as ctrl

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "crates", "antisway-fuzzy", "tests", "data")
OUTPUTS = ["dKp", "dKi", "dKd"]


def probe_points(seed=20240521):
    """A 13 x 13 grid over the ranges plus 60 seeded random points, all on a 0.25 / 0.125 lattice
    so that scikit-fuzzy's interpolation of input memberships on its universe is exact."""
    pts = [(-30.0 + 5.0 * i, -15.0 + 2.5 * j) for i in range(13) for j in range(13)]
    rng = random.Random(seed)
    for _ in range(60):
        pts.append((rng.randint(-120, 120) * 0.25, rng.randint(-120, 120) * 0.125))
    return pts


def out_of_range_points():
    return [(45.0, 0.0), (-31.0, 16.0), (0.0, -40.0), (100.0, 100.0)]


def write(name, header, rows, provenance):
    path = os.path.join(DATA, name)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([repr(float(x)) for x in r])
    provenance.append(name)
    print("wrote", path, len(rows), "rows")


def load_fll(stem, resolution):
    engine = fl.FllImporter().from_file(os.path.join(ROOT, "controllers", stem + ".fll"))
    for o in engine.output_variables:
        o.defuzzifier = fl.Centroid(resolution)
    return engine


def run_fuzzylite(engine, pts):
    rows = []
    e_in, ec_in = engine.input_variable("e"), engine.input_variable("ec")
    for e, ec in pts:
        e_in.value = e
        ec_in.value = ec
        engine.process()
        rows.append([e, ec] + [float(np.asarray(engine.output_variable(n).value).item()) for n in OUTPUTS])
    return rows


def paper_sets(stem):
    """(name, lo, hi, [(term, params)]) read back from the pyfuzzylite engine."""
    engine = fl.FllImporter().from_file(os.path.join(ROOT, "controllers", stem + ".fll"))
    ins = [(v.name, v.minimum, v.maximum, [(t.name, (t.mean, t.standard_deviation)) for t in v.terms])
           for v in engine.input_variables]
    outs = [(v.name, v.minimum, v.maximum, [(t.name, (t.left, t.top, t.right)) for t in v.terms])
            for v in engine.output_variables]
    rules = []
    for r in engine.rule_blocks[0].rules:
        # "if e is X and ec is Y then dKp is A and dKi is B and dKd is C"
        words = r.text.split()
        rules.append((words[3], words[7], [words[11], words[15], words[19]]))
    return ins, outs, rules


def skfuzzy_manual(stem, pts, n):
    """Mamdani min/max with scikit-fuzzy's gaussmf, trimf and defuzz(..., 'centroid') on an
    n-point output universe: the 'same discretization' reference for Sampling::Trapezoidal(n)."""
    ins, outs, rules = paper_sets(stem)
    universes = [np.linspace(lo, hi, n) for (_, lo, hi, _) in outs]
    term_mfs = [{t: fuzz.trimf(u, list(p)) for t, p in terms} for u, (_, _, _, terms) in zip(universes, outs)]
    rows = []
    for e, ec in pts:
        x = [min(max(e, ins[0][1]), ins[0][2]), min(max(ec, ins[1][1]), ins[1][2])]
        mu = [{t: float(fuzz.gaussmf(np.array([xv]), p[0], p[1])[0]) for t, p in terms}
              for xv, (_, _, _, terms) in zip(x, ins)]
        agg = [np.zeros(n) for _ in outs]
        for a, b, cons in rules:
            w = min(mu[0][a], mu[1][b])
            for k, c in enumerate(cons):
                agg[k] = np.fmax(agg[k], np.fmin(w, term_mfs[k][c]))
        rows.append([e, ec] + [fuzz.defuzz(universes[k], agg[k], "centroid") for k in range(len(outs))])
    return rows


def matlab_rule(stem, pts, n=101):
    """MATLAB's documented rule (n points including both ends, sum(x.*mf)/sum(mf)) computed with
    numpy. Not MATLAB itself: a cross-check of Sampling::Samples(101)."""
    ins, outs, rules = paper_sets(stem)
    universes = [np.linspace(lo, hi, n) for (_, lo, hi, _) in outs]
    term_mfs = [{t: fuzz.trimf(u, list(p)) for t, p in terms} for u, (_, _, _, terms) in zip(universes, outs)]
    rows = []
    for e, ec in pts:
        mu = [{t: float(np.exp(-((xv - p[0]) ** 2) / (2 * p[1] ** 2))) for t, p in terms}
              for xv, (_, _, _, terms) in zip((e, ec), ins)]
        agg = [np.zeros(n) for _ in outs]
        for a, b, cons in rules:
            w = min(mu[0][a], mu[1][b])
            for k, c in enumerate(cons):
                agg[k] = np.fmax(agg[k], np.fmin(w, term_mfs[k][c]))
        rows.append([e, ec] + [float(np.sum(universes[k] * agg[k]) / np.sum(agg[k])) for k in range(len(outs))])
    return rows


def skfuzzy_control(stem, pts, n_out):
    """scikit-fuzzy's ControlSystem (it adds the α-cut crossings to the universe) with an
    n_out-point output universe: near-exact for large n_out."""
    ins, outs, rules = paper_sets(stem)
    ant = []
    for (name, lo, hi, terms), step in zip(ins, (0.25, 0.125)):
        u = np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)
        v = ctrl.Antecedent(u, name)
        for t, (mean, sd) in terms:
            v[t] = fuzz.gaussmf(u, mean, sd)
        ant.append(v)
    con = []
    for name, lo, hi, terms in outs:
        u = np.linspace(lo, hi, n_out)
        v = ctrl.Consequent(u, name, defuzzify_method="centroid")
        for t, p in terms:
            v[t] = fuzz.trimf(u, list(p))
        con.append(v)
    crules = [ctrl.Rule(ant[0][a] & ant[1][b], tuple(con[k][c] for k, c in enumerate(cons))) for a, b, cons in rules]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(crules))
    rows = []
    for e, ec in pts:
        sim.input["e"] = e
        sim.input["ec"] = ec
        sim.compute()
        rows.append([e, ec] + [float(sim.output[n]) for n in OUTPUTS])
    return rows, sim


def main():
    os.makedirs(DATA, exist_ok=True)
    pts = probe_points()
    written = []
    header = ["e", "ec"] + OUTPUTS
    for stem in ("paper_fuzzy_pid", "paper_fuzzy_pid_classic_dkd"):
        write(f"{stem}.pyfuzzylite_centroid100.csv", header,
              run_fuzzylite(load_fll(stem, 100), pts + out_of_range_points()), written)
    stem = "paper_fuzzy_pid"
    write(f"{stem}.pyfuzzylite_centroid100000.csv", header, run_fuzzylite(load_fll(stem, 100000), pts), written)
    write(f"{stem}.skfuzzy_defuzz101.csv", header, skfuzzy_manual(stem, pts, 101), written)
    rows, _ = skfuzzy_control(stem, pts, 100001)
    write(f"{stem}.skfuzzy_controlsystem100001.csv", header, rows, written)
    write(f"{stem}.numpy_matlab_rule101.csv", header, matlab_rule(stem, pts), written)
    export()
    print("versions: python", sys.version.split()[0], "numpy", np.__version__, "pyfuzzylite", fl.__version__,
          "scikit-fuzzy", fuzz.__version__)


def timing(repeats=300):
    """Per-evaluation cost (3 outputs) of the paper controller: CPU time of this process
    (time.process_time, robust to other jobs sharing the machine) and wall time."""
    pts = probe_points()
    res = {}

    def clock(label, n, body):
        w0, c0 = time.perf_counter(), time.process_time()
        body()
        res[label] = ((time.process_time() - c0) / n, (time.perf_counter() - w0) / n)

    for r in (100, 1000):
        eng = load_fll("paper_fuzzy_pid", r)
        e_in, ec_in = eng.input_variable("e"), eng.input_variable("ec")

        def one_by_one():
            for k in range(repeats):
                e_in.value, ec_in.value = pts[k % len(pts)]
                eng.process()

        clock(f"pyfuzzylite Centroid {r}, one point per process()", repeats, one_by_one)
        batch = 10_000
        xs = np.array([pts[k % len(pts)] for k in range(batch)])

        def vectorised():
            e_in.value, ec_in.value = xs[:, 0], xs[:, 1]
            eng.process()

        clock(f"pyfuzzylite Centroid {r}, {batch} points per process() (numpy)", batch, vectorised)
    _, sim = skfuzzy_control("paper_fuzzy_pid", pts[:1], 101)
    n = max(repeats // 3, 50)

    def sk():
        for k in range(n):
            sim.input["e"], sim.input["ec"] = pts[k % len(pts)]
            sim.compute()

    clock("scikit-fuzzy ControlSystem, 101-point output universe", n, sk)
    for k, (cpu, wall) in res.items():
        print(f"{k}: {cpu * 1e6:.0f} µs CPU, {wall * 1e6:.0f} µs wall per evaluation")


def export():
    """pyfuzzylite's own FllExporter writing the controller it read (with Centroid 100): checks
    that antisway reads what fuzzylite writes (tests/files.rs)."""
    eng = load_fll("paper_fuzzy_pid", 100)
    path = os.path.join(DATA, "paper_fuzzy_pid.pyfuzzylite_export.fll")
    with open(path, "w") as f:
        f.write(fl.FllExporter().to_string(eng))
    print("wrote", path)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--timing":
        timing()
    elif len(sys.argv) > 1 and sys.argv[1] == "--export":
        export()
    else:
        main()
