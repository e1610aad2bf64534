//! docs/robustness.md, docs/cluster.md and README.md's sweep paragraph ("Over 1 000 sampled
//! crossings…") quote the default sweep (`antisway sweep sweeps/default.toml`): this test reads
//! each number from the sweep's committed `docs/robustness/aggregate.json` (and the two
//! `optimize` runs' `sweeps/tuned/optimize*.json`, the specs, the fuzzy tables, the spec
//! checks' bounds), formats it at the doc's precision and checks that the doc says it — so a
//! sweep re-run that moves a number cannot leave a doc stale.
//!
//! The committed JSON is itself checked to be what `antisway sweep sweeps/default.toml` writes
//! now, by the CLI's test `the_default_sweep_writes_the_committed_aggregate` (sweep_cli.rs), and
//! the `optimize*.json` and tuned controllers to be what the two `optimize` runs write, by
//! `the_optimize_runs_write_the_committed_tuned_controllers` (the same file).
//!
//! The tables of the runs that take seconds to minutes (the ideal-sensor and sensor-noise
//! variants of the default sweep, the whole crossing, the diagnosis sweeps, the `antisway
//! scan` tables) are checked against their runs' small outputs, which `tools/docs_data.sh`
//! remakes and commits under `docs/robustness/data/` (its README names the commit they are
//! from); nothing here reruns them. Not checked: the 10 000-sample run, `analyze` figures,
//! what only a run's samples.csv holds, and timings.

use std::path::Path;
use std::sync::OnceLock;

use antisway_control::ControllerConfig;
use antisway_sim::{builtin, Scenario};
use antisway_sweep::optimize::Outcome;
use antisway_sweep::sim_eval::{tabulate_schedules, SimController};
use antisway_sweep::{Aggregate, ControllerAggregate, Distribution, SweepSpec, Value};
use antisway_testkit::{grouped, power_of_ten, workspace_root, Doc};

/// The default sweep's controllers in its spec's order: the spec entry, the short name the
/// docs' smaller tables give it, and the description the main table adds to its entry.
const CONTROLLERS: [(&str, &str, &str); 7] = [
    ("none.toml", "none", "(no control)"),
    ("paper_pid.toml", "paper PID", "(the paper's PID)"),
    (
        "paper_fuzzy_pid.toml",
        "paper fuzzy PID",
        "(the paper's fuzzy PID, rules as printed)",
    ),
    (
        "feedforward_fuzzy_pid.toml",
        "feedforward fuzzy PID",
        "(ours, issue 5)",
    ),
    (
        "tuned/tuned_fuzzy_pid.toml",
        "tuned fuzzy PID",
        "(the paper's fuzzy PID, optimised here)",
    ),
    (
        "tuned/tuned_feedforward_fuzzy_pid.toml",
        "tuned feedforward fuzzy PID",
        "(ours, optimised against sensor noise)",
    ),
    (
        "tuned/margin_pid.toml",
        "margin-design PID",
        "(the paper's PID re-designed on the linear loop, session 10)",
    ),
];

const NONE: &str = "none.toml";
const PID: &str = "paper_pid.toml";
const FUZZY: &str = "paper_fuzzy_pid.toml";
const FEEDFORWARD: &str = "feedforward_fuzzy_pid.toml";
const TUNED_FUZZY: &str = "tuned/tuned_fuzzy_pid.toml";
const TUNED_FEEDFORWARD: &str = "tuned/tuned_feedforward_fuzzy_pid.toml";
const MARGIN: &str = "tuned/margin_pid.toml";

fn read(path: &str) -> String {
    let full = workspace_root().join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("cannot read {}: {e}", full.display()))
}

/// The default sweep's committed aggregate, read with the code's own types (a field the code
/// no longer writes, or a new one it needs, fails here).
fn aggregate() -> &'static Aggregate {
    static AGGREGATE: OnceLock<Aggregate> = OnceLock::new();
    AGGREGATE.get_or_init(|| {
        let a: Aggregate = serde_json::from_str(&read("docs/robustness/aggregate.json"))
            .expect("aggregate.json reads as the code's Aggregate");
        let spec = spec("sweeps/default.toml");
        // The JSON is that spec's run, with the controllers the quotes below name.
        assert_eq!((a.samples, a.seed), (spec.samples, spec.seed));
        assert_eq!(a.safety, spec.safety);
        let entries: Vec<&str> = a
            .controllers
            .iter()
            .map(|c| c.controller.as_str())
            .collect();
        assert_eq!(entries, spec.controllers);
        assert_eq!(entries, CONTROLLERS.map(|c| c.0));
        a
    })
}

fn controller(entry: &str) -> &'static ControllerAggregate {
    entry_of(aggregate(), entry)
}

/// The stored comparison of `a` with `b`, turned round if it was stored as (b, a): (runs
/// where a's peak was the lower, the median of a − b, its 95 % interval, the sign test's p).
fn paired(a: &str, b: &str) -> (u64, u64, f64, [f64; 2], f64) {
    let agg = aggregate();
    agg.paired
        .iter()
        .find_map(|p| {
            let ci = p.median_difference_ci95_mm?;
            if p.controller == a && p.against == b {
                Some((
                    p.lower,
                    p.samples,
                    p.median_difference_mm,
                    ci,
                    p.sign_test_p,
                ))
            } else if p.controller == b && p.against == a {
                let (m, ci) = (-p.median_difference_mm, [-ci[1], -ci[0]]);
                Some((p.higher, p.samples, m, ci, p.sign_test_p))
            } else {
                None
            }
        })
        .unwrap_or_else(|| panic!("no paired comparison of {a} and {b}"))
}

/// The three parameters with the largest |ρ| (strongest first), as the sweep prints them.
fn strongest(c: &ControllerAggregate) -> Vec<(&str, f64)> {
    let mut r = c.strongest_correlations();
    r.truncate(3);
    r
}

fn rho(c: &ControllerAggregate, parameter: &str) -> f64 {
    c.peak_offset_rank_correlation
        .iter()
        .find(|p| p.parameter == parameter)
        .and_then(|p| p.spearman)
        .unwrap_or_else(|| panic!("no ρ of {parameter} for {}", c.controller))
}

fn spec(path: &str) -> SweepSpec {
    SweepSpec::parse_unchecked(&read(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A correlation as the docs' tables write it: sign (a true minus) and two decimals.
fn signed(x: f64) -> String {
    let s = format!("{:+.2}", x);
    s.replacen('-', "−", 1)
}

/// A rate in per cent as the smaller tables write it: one decimal, none if it is 0.
fn per_cent(rate: f64) -> String {
    let s = format!("{:.1}", rate * 100.0);
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// `x` to two significant figures (README's precision for the ideal-sensor p99s).
fn two_figures(x: f64) -> String {
    let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// The cells of the markdown table whose header row starts with `header`, row by row.
fn table_rows(doc: &str, header: &str) -> Vec<Vec<String>> {
    let mut lines = doc.lines().skip_while(|l| !l.starts_with(header));
    assert!(lines.next().is_some(), "no table headed {header:?}");
    lines
        .skip(1) // the |---| row
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn uniform(spec: &SweepSpec, name: &str) -> (f64, f64) {
    match &spec.parameters[name] {
        Distribution::Uniform { low, high } => (*low, *high),
        d => panic!("{name} is {d:?}, not uniform"),
    }
}

fn normal(spec: &SweepSpec, name: &str) -> (f64, f64, Option<f64>) {
    match &spec.parameters[name] {
        Distribution::Normal { mean, std, min, .. } => (*mean, *std, *min),
        d => panic!("{name} is {d:?}, not normal"),
    }
}

/// A sweep table's row as the doc writes it: the label, p50, p95, p99 and max of peak |δ| (mm)
/// and the limit-crossing rate with its Wilson interval (%).
fn table_row(label: &str, c: &ControllerAggregate) -> String {
    let q = &c.peak_offset_mm;
    let [lo, hi] = c.limit_crossing_rate_ci95;
    format!(
        "| {label} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} % [{:.1}, {:.1}] |",
        q.p50,
        q.p95,
        q.p99,
        q.max,
        c.limit_crossing_rate * 100.0,
        lo * 100.0,
        hi * 100.0
    )
}

/// The main table, one quote a row: p50, p95, p99 and max of peak |δ| and the limit-crossing
/// rate with its Wilson interval.
#[test]
fn the_default_sweeps_table_is_aggregate_json() {
    let mut doc = Doc::open("docs/robustness.md");
    for (entry, _, description) in CONTROLLERS {
        doc.says(&table_row(
            &format!("`{entry}` {description}"),
            controller(entry),
        ));
    }
    let a = aggregate();
    doc.says(&format!("with {} sampled scenarios", grouped(a.samples)));
    doc.says(&format!(
        "Safety limit: peak |δ| > {} mm.",
        a.safety.max_peak_offset_mm
    ));
    // No run of the committed sweep had an unresolved friction event (the doc's runs say so).
    for c in &a.controllers {
        assert_eq!(c.runs_with_unresolved_events, 0, "{}", c.controller);
    }
    doc.finish();
}

/// What drives the peak: the three strongest parameters per controller, and the prose that
/// reads them.
#[test]
fn the_rank_correlations_are_aggregate_json() {
    let mut doc = Doc::open("docs/robustness.md");
    for (entry, short, _) in CONTROLLERS {
        let cells: Vec<String> = strongest(controller(entry))
            .iter()
            .map(|(p, r)| format!("{p} {}", signed(*r)))
            .collect();
        doc.says(&format!("| {short} | {} |", cells.join(" | ")));
    }
    let runs = controller(NONE).runs;
    doc.says(&format!(
        "({:.2} at N = {})",
        2.0 / (runs as f64).sqrt(),
        grouped(runs)
    ));
    doc.says(&format!(
        "Sensor noise is at {} (the bars' sanity check",
        signed(rho(controller(NONE), "sensor_noise"))
    ));
    // "It is the strongest parameter for every working controller": all but no control and
    // the diverging paper fuzzy PID.
    let working = [PID, FEEDFORWARD, TUNED_FUZZY, TUNED_FEEDFORWARD, MARGIN];
    for entry in working {
        assert_eq!(strongest(controller(entry))[0].0, "sensor_noise", "{entry}");
    }
    let fuzzy = controller(FUZZY);
    doc.says(&format!(
        "a little smaller with a heavier payload (ρ {})",
        signed(rho(fuzzy, "payload_mass"))
    ));
    doc.says(&format!(
        "Since {:.0} % of its runs diverge",
        fuzzy.limit_crossing_rate * 100.0
    ));
    doc.finish();
}

/// The bullets on the paper fuzzy PID, the tuned controllers and the feedforward design that
/// quote the default sweep and the two `optimize` runs' held-out results.
#[test]
fn the_bullets_quote_the_sweep_and_the_tunings() {
    let mut doc = Doc::open("docs/robustness.md");
    let a = aggregate();
    let (pid, fuzzy, ff) = (controller(PID), controller(FUZZY), controller(FEEDFORWARD));
    let (tuned, tuned_ff) = (controller(TUNED_FUZZY), controller(TUNED_FEEDFORWARD));
    let fuzzy_rate = fuzzy.limit_crossing_rate * 100.0;
    // The diverged swing's typical peak, to two figures, and its swing angle.
    let diverged = (fuzzy.peak_offset_mm.p50 / 10.0).round() * 10.0;
    doc.says(&format!(
        "is unstable on this plant in {fuzzy_rate:.0} % of the sampled crossings** (peak |δ| ≈ \
         {diverged} mm, max |β| ≈ {:.0}°",
        fuzzy.max_swing_angle_deg.p50
    ));
    doc.says(&format!(
        "Its peak is ≈ {diverged} mm, where the diverged swing ends"
    ));
    doc.says(&format!(
        "The {:.0} % that survive are samples",
        100.0 - fuzzy_rate
    ));

    // The fuzzy PID's tuning (sweeps/optimize.toml → sweeps/tuned/optimize.json).
    let opt: Outcome = serde_json::from_str(&read("sweeps/tuned/optimize.json")).unwrap();
    let opt_spec = spec("sweeps/optimize.toml");
    let tuned_value = |o: &Outcome, name: &str| {
        let i = o.names.iter().position(|n| n == name).unwrap();
        (o.initial[i], o.tuned[i])
    };
    doc.says(&format!(
        "over {} training scenarios of seed {}, {} iterations, {} evaluations;",
        opt.train_samples, opt_spec.seed, opt.iterations, opt.evaluations
    ));
    let (kp, ki, kd) = (
        tuned_value(&opt, "pid.kp"),
        tuned_value(&opt, "pid.ki"),
        tuned_value(&opt, "pid.kd"),
    );
    let dkd = tuned_value(&opt, "fuzzy.correction_gains.2");
    doc.says(&format!(
        "Kp0 {} → {:.4}, Ki0 {} → {:.3}, Kd0 {} → {:.5}, and the ΔKd output scaling {} → {:.1e}",
        kp.0, kp.1, ki.0, ki.1, kd.0, kd.1, dkd.0, dkd.1
    ));
    doc.says(&format!(
        "({} scenarios from another seed stream) p95 fell from {:.1} to {:.2} mm and p99 from \
         {:.1} to {:.2} mm",
        opt.test_samples,
        opt.test_initial.peak_offset_mm.p95,
        opt.test_tuned.peak_offset_mm.p95,
        opt.test_initial.peak_offset_mm.p99,
        opt.test_tuned.peak_offset_mm.p99
    ));
    assert_eq!(opt.test_initial_mm, opt.test_initial.peak_offset_mm.p95);
    doc.says(&format!(
        "({} further scenarios of seed {}, none of them seen in training) its p99 is {:.3} mm \
         against the paper fuzzy PID's {:.3} mm, and it edges out the paper's PID ({:.3} mm) \
         with no limit crossing",
        grouped(a.samples),
        a.seed,
        tuned.peak_offset_mm.p99,
        fuzzy.peak_offset_mm.p99,
        pid.peak_offset_mm.p99
    ));
    assert!(tuned.peak_offset_mm.p99 < pid.peak_offset_mm.p99);
    assert_eq!(tuned.limit_crossings, 0);

    // The untuned feedforward design, and its tuning (→ optimize_feedforward.json).
    doc.says(&format!(
        "worse than the plain PID here (p99 {:.1} mm, {:.1} % crossings)",
        ff.peak_offset_mm.p99,
        ff.limit_crossing_rate * 100.0
    ));
    assert!(ff.peak_offset_mm.p99 > pid.peak_offset_mm.p99);
    let opt_ff: Outcome =
        serde_json::from_str(&read("sweeps/tuned/optimize_feedforward.json")).unwrap();
    let opt_ff_spec = spec("sweeps/optimize_feedforward.toml");
    assert_eq!(opt_ff_spec.seed, opt_spec.seed);
    assert_eq!(opt_ff.train_samples, opt.train_samples);
    doc.says(&format!(
        "{} training scenarios of seed {} as the fuzzy PID's tuning (Nelder–Mead, {} \
         iterations, {} evaluations,",
        opt_ff.train_samples, opt_ff_spec.seed, opt_ff.iterations, opt_ff.evaluations
    ));
    let (dkp, ec) = (
        tuned_value(&opt_ff, "fuzzy.correction_gains.0"),
        tuned_value(&opt_ff, "fuzzy.error_rate_gain"),
    );
    let (kp, ki) = (
        tuned_value(&opt_ff, "pid.kp"),
        tuned_value(&opt_ff, "pid.ki"),
    );
    assert_eq!((dkp.0, ec.0), (1.0, 1.0));
    doc.says(&format!(
        "ΔKp × {:.3}, ec × {:.3}, Kp0 {} → {:.2}, Ki0 {} → {:.3}",
        dkp.1, ec.1, kp.0, kp.1, ki.0, ki.1
    ));
    let (before, after) = (&opt_ff.test_initial, &opt_ff.test_tuned);
    doc.says(&format!(
        "Held-out ({} scenarios): p95 {:.2} → {:.2} mm, p99 {:.2} → {:.2} mm, crossings {} % → \
         {} %",
        opt_ff.test_samples,
        before.peak_offset_mm.p95,
        after.peak_offset_mm.p95,
        before.peak_offset_mm.p99,
        after.peak_offset_mm.p99,
        per_cent(before.limit_crossing_rate),
        per_cent(after.limit_crossing_rate)
    ));
    doc.says(&format!(
        "On the default sweep it has p99 {:.3} mm and no crossing: far better than the untuned \
         feedforward and the paper's fuzzy PID, but not better than the paper's PID ({:.3} mm) \
         or the tuned fuzzy PID ({:.3} mm)",
        tuned_ff.peak_offset_mm.p99, pid.peak_offset_mm.p99, tuned.peak_offset_mm.p99
    ));
    assert_eq!(tuned_ff.limit_crossings, 0);
    assert!(tuned_ff.peak_offset_mm.p99 > pid.peak_offset_mm.p99);
    doc.finish();
}

/// "A PID designed on the linear loop" and its sample-by-sample block, which is what the
/// sweep prints from `paired` (rebuilt here as the CLI formats it).
#[test]
fn the_margin_pid_and_the_paired_comparisons_are_aggregate_json() {
    let mut doc = Doc::open("docs/robustness.md");
    let a = aggregate();
    let (pid, tuned, margin) = (controller(PID), controller(TUNED_FUZZY), controller(MARGIN));
    // "the lowest p50, p95 and p99 of all seven controllers".
    let lowest = |stat: fn(&ControllerAggregate) -> f64| {
        a.controllers
            .iter()
            .min_by(|x, y| stat(x).total_cmp(&stat(y)))
            .unwrap()
            .controller
            .as_str()
    };
    assert_eq!(lowest(|c| c.peak_offset_mm.p50), MARGIN);
    assert_eq!(lowest(|c| c.peak_offset_mm.p95), MARGIN);
    assert_eq!(lowest(|c| c.peak_offset_mm.p99), MARGIN);
    assert_eq!(
        a.controllers.len(),
        7,
        "the doc says \"all seven controllers\""
    );
    let p99 = |c: &ControllerAggregate| c.peak_offset_mm.p99;
    doc.says(&format!(
        "it has the lowest p50, p95 and p99 of all seven controllers: p99 {:.3} mm, {:.0} % \
         below the paper's PID ({:.3}) and {:.0} % below the fuzzy PID that `optimize` tuned on \
         this spec's distribution ({:.3}); its largest peak is higher than that fuzzy PID's \
         ({:.3} against {:.3} mm)",
        p99(margin),
        (1.0 - p99(margin) / p99(pid)) * 100.0,
        p99(pid),
        (1.0 - p99(margin) / p99(tuned)) * 100.0,
        p99(tuned),
        margin.peak_offset_mm.max,
        tuned.peak_offset_mm.max
    ));
    assert!(margin.peak_offset_mm.max > tuned.peak_offset_mm.max);
    doc.says(&format!(
        "(Spearman's ρ {}; the paper's PID {}, the tuned fuzzy PID {})",
        signed(rho(margin, "sensor_noise")),
        signed(rho(pid, "sensor_noise")),
        signed(rho(tuned, "sensor_noise"))
    ));
    doc.says(&format!(
        "Its p99 is {:.2} mm below the tuned fuzzy PID's and {:.2} mm below the paper PID's",
        p99(tuned) - p99(margin),
        p99(pid) - p99(margin)
    ));

    // The printed block: every controller against the one with the lowest p99.
    let best = lowest(|c| c.peak_offset_mm.p99);
    doc.says(&format!(
        "sample by sample against {best} (the lowest p99; same scenarios and noise): lower in, \
         median of the difference in peak |δ| [95 % CI] mm, sign test p"
    ));
    let p_value = |p: f64| {
        if p < 1e-16 {
            "< 1e-16".to_string()
        } else {
            format!("{p:.2e}")
        }
    };
    for c in a.controllers.iter().filter(|c| c.controller != best) {
        let (lower, n, median, [lo, hi], p) = paired(&c.controller, best);
        doc.says(&format!(
            "{} lower in {lower} of {n}, {median:+.3} [{lo:+.3}, {hi:+.3}], p {}",
            c.controller,
            p_value(p)
        ));
    }
    // The prose that reads two of those lines (p at two figures there).
    let (pid_lower, n, pid_median, _, pid_p) = paired(PID, best);
    let (_, _, tuned_median, _, tuned_p) = paired(TUNED_FUZZY, best);
    let short_p = |p: f64| {
        if p < 1e-16 {
            "< 1e-16".to_string()
        } else {
            format!("{p:.1e}")
        }
    };
    doc.says(&format!(
        "beyond chance (p {} and {}), but by little: a median {:.3} and {:.3} mm per crossing, \
         and the paper's PID is the lower one in {:.0} % of the samples",
        short_p(pid_p),
        short_p(tuned_p),
        pid_median,
        tuned_median,
        pid_lower as f64 / n as f64 * 100.0
    ));
    doc.finish();
}

/// README's sweep paragraph (its ideal-sensor sentence is checked with that run's table).
#[test]
fn the_readmes_sweep_paragraph_is_aggregate_json() {
    let mut readme = Doc::open("README.md");
    let (fuzzy, tuned) = (controller(FUZZY), controller(TUNED_FUZZY));
    readme.says(&format!(
        "Over {} sampled crossings with friction, wind, payload and sensor errors",
        grouped(aggregate().samples)
    ));
    readme.says(&format!(
        "keeps p99 peak |δ| at {:.2} mm where the printed one loses the swing in {:.0} % of runs",
        tuned.peak_offset_mm.p99,
        fuzzy.limit_crossing_rate * 100.0
    ));
    let working = [PID, FEEDFORWARD, TUNED_FUZZY, TUNED_FEEDFORWARD, MARGIN];
    let noise: Vec<f64> = working
        .iter()
        .map(|e| rho(controller(e), "sensor_noise"))
        .collect();
    let (lo, hi) = span(noise.iter().copied());
    readme.says(&format!(
        "(Spearman's ρ {} to {}, printed by the sweep",
        signed(lo),
        signed(hi)
    ));
    readme.finish();
}

/// The default sweep's conditions as its section describes them, from the specs and the
/// base scenario; the fuzzy tables' error the run prints.
#[test]
fn the_default_sweeps_conditions_are_its_specs() {
    let mut doc = Doc::open("docs/robustness.md");
    let s = spec("sweeps/default.toml");
    let base = Scenario::from_toml_str(builtin::scenario_text(&s.scenario).unwrap()).unwrap();
    doc.says(&format!(
        "the paper's crossing (`{}`, {} s at {} kHz control) with {} sampled scenarios",
        s.scenario,
        base.duration,
        base.integration.control_rate / 1000.0,
        grouped(s.samples)
    ));
    let (mean, std, min) = normal(&s, "static_friction_torque");
    let (fv_lo, fv_hi) = uniform(&s, "friction_variation");
    let (sides, weights) = match &s.parameters["wind_side"] {
        Distribution::Choice {
            values,
            weights: Some(w),
        } => {
            let names: Vec<String> = values
                .iter()
                .map(|v| match v {
                    Value::Text(t) => t.clone(),
                    Value::Number(x) => x.to_string(),
                })
                .collect();
            let sum: f64 = w.iter().sum();
            let shares: Vec<String> = w
                .iter()
                .map(|x| format!("{:.0}", x / sum * 100.0))
                .collect();
            (names.join("/"), shares.join("/"))
        }
        d => panic!("wind_side is {d:?}"),
    };
    let (ws_lo, ws_hi) = uniform(&s, "wind_speed");
    doc.says(&format!(
        "static friction torque N({mean:.1}, {std}) N·m truncated at {}, along-line friction \
         variation U({fv_lo}, {fv_hi}), wind side {sides} ({weights} %), wind speed U({ws_lo}, \
         {ws_hi}) m/s (F = ½ρAV² up to ≈ {:.1} N)",
        min.unwrap(),
        // Eq. 12 at the top speed, with the base scenario's box area and air density.
        0.5 * base.wind.air_density * base.wind.area * ws_hi * ws_hi
    ));
    let (st_lo, st_hi) = uniform(&s, "wind_start");
    let (wd_lo, wd_hi) = uniform(&s, "wind_duration");
    let (ti_lo, ti_hi) = uniform(&s, "turbulence_intensity");
    let mu = match &s.parameters["payload_mass"] {
        Distribution::LogNormal { mu, .. } => *mu,
        d => panic!("payload_mass is {d:?}"),
    };
    let (sn_lo, sn_hi) = uniform(&s, "sensor_noise");
    let (sb_mean, sb_std, _) = normal(&s, "sensor_bias");
    doc.says(&format!(
        "wind start U({st_lo}, {st_hi}) s and duration U({wd_lo}, {wd_hi}) s, Dryden turbulence \
         intensity U({ti_lo}, {ti_hi}), payload on the box log-normal (median {:.2} kg), \
         angle-sensor noise U({}, {}) mrad and bias N({}, {}) mrad",
        mu.exp(),
        sn_lo * 1e3,
        sn_hi * 1e3,
        sb_mean * 1e3,
        sb_std * 1e3
    ));

    // The schedule tables the run builds (one per rule base and input domain, shared by the
    // four fuzzy controllers) and their largest error, as the run prints it.
    let grid = s.fuzzy_surface_grid.expect("the default sweep tabulates");
    let mut fuzzy: Vec<SimController> = s
        .controllers
        .iter()
        .map(|e| sim_controller(e, &workspace_root().join("sweeps")))
        .filter(|c| c.config.kind.needs_schedule())
        .collect();
    assert_eq!(fuzzy.len(), 4);
    let errors: Vec<Vec<f64>> = tabulate_schedules(&mut fuzzy, grid)
        .unwrap()
        .into_iter()
        .map(Option::unwrap)
        .collect();
    assert!(errors.iter().all(|e| *e == errors[0]), "{errors:?}");
    let e = &errors[0];
    doc.says(&format!(
        "Fuzzy schedules are tabulated on {grid} × {grid} points (largest error vs the exact \
         engine, printed by the run: ΔKp {:.2e}, ΔKi {:.2e}, ΔKd {:.2e})",
        e[0], e[1], e[2]
    ));

    // The other specs the section names.
    let full = spec("sweeps/full_crossing.toml");
    let (fs_lo, fs_hi) = uniform(&full, "wind_start");
    doc.says(&format!(
        "is the default sweep's conditions (wind start U({fs_lo}, {fs_hi}) s, so that it may \
         blow on either arm's crossing) with {} samples",
        full.samples
    ));
    let perf = spec("sweeps/perf.toml");
    assert_eq!(perf.controllers, s.controllers[..perf.controllers.len()]);
    doc.says(&format!(
        "The same distributions over {} samples for the first {} controllers (`antisway sweep \
         sweeps/perf.toml`",
        grouped(perf.samples),
        ["one", "two", "three", "four", "five", "six"][perf.controllers.len() - 1]
    ));
    doc.finish();
}

/// cluster.md's progress line counts the default sweep's runs (its times are one run's).
#[test]
fn the_cluster_doc_counts_the_default_sweeps_runs() {
    let mut doc = Doc::open("docs/cluster.md");
    let s = spec("sweeps/default.toml");
    let runs = s.samples * s.controllers.len() as u64;
    doc.says(&format!(
        "(`antisway sweep sweeps/default.toml` on this project's 2-core machine: `sweep: {}/{runs} \
         runs (10 %),",
        runs / 10
    ));
    doc.says(&format!(
        "N at most {}",
        grouped(antisway_sweep::shard::MAX_SHARDS)
    ));
    doc.finish();
}

/// The bounds a spec is refused beyond, as the spec's section lists them: the code's own
/// constants.
#[test]
fn the_specs_bounds_are_the_codes_constants() {
    use antisway_sweep::spec::{
        MAX_DELAY_MARGIN_MS, MAX_INITIAL_STEP, MAX_ITERATIONS, MAX_LIMIT_MM, MAX_SAMPLES,
        MAX_TRAIN_SAMPLES, MAX_WEIGHT_RATIO, MIN_DELAY_MARGIN_MS, MIN_INITIAL_STEP, MIN_LIMIT_DEG,
        MIN_LIMIT_MM, MIN_UNIFORM_WIDTH,
    };
    let mut doc = Doc::open("docs/robustness.md");
    doc.says(&format!(
        "A sweep has at most {} samples (`MAX_SAMPLES`",
        power_of_ten(MAX_SAMPLES as f64)
    ));
    doc.says(&format!(
        "a safety limit outside {MIN_LIMIT_MM:e} … {MAX_LIMIT_MM:e} mm (a swing limit outside \
         {MIN_LIMIT_DEG:e} …"
    ));
    doc.says(&format!(
        "`optimize.initial_step` outside {MIN_INITIAL_STEP:e} … {MAX_INITIAL_STEP} and \
         `min_delay_margin_ms` outside {MIN_DELAY_MARGIN_MS:e} … {MAX_DELAY_MARGIN_MS:e} ms, \
         `optimize.max_iterations` above {} and `optimize.train_samples` above {} (the \
         training set",
        grouped(MAX_ITERATIONS),
        grouped(MAX_TRAIN_SAMPLES)
    ));
    doc.says(&format!(
        "a uniform narrower than {MIN_UNIFORM_WIDTH:e}, a log-normal"
    ));
    doc.says(&format!(
        "a choice weight more than {} times smaller than the largest",
        power_of_ten(MAX_WEIGHT_RATIO)
    ));
    let k = antisway_sweep::sim_eval::REACH_SIGMAS;
    doc.says(&format!(
        "`min`/`max`, or mean ± {k}σ on an open side; log-normal: e^(μ ± {k}σ)"
    ));
    doc.finish();
}

/// A controller as a spec entry names it (the CLI's lookup, for what the default sweep
/// uses): a file relative to the spec's directory, else a file shipped in `controllers/`.
fn sim_controller(entry: &str, spec_dir: &Path) -> SimController {
    let own = spec_dir.join(entry);
    let (path, dir) = if own.is_file() {
        (own, spec_dir.join(entry).parent().unwrap().to_path_buf())
    } else {
        let shipped = workspace_root().join("controllers");
        (shipped.join(entry), shipped)
    };
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("controller {entry}: {}: {e}", path.display()));
    let config: ControllerConfig =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let engine = config
        .fuzzy
        .file
        .as_ref()
        .filter(|_| config.kind.needs_schedule())
        .map(|f| {
            let fis = dir.join(f);
            let format = fis
                .extension()
                .and_then(|e| e.to_str())
                .and_then(antisway_fuzzy::FileFormat::of_extension)
                .unwrap_or_else(|| panic!("{}: not a .fis or .fll file", fis.display()));
            format
                .read(&std::fs::read_to_string(&fis).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", fis.display()))
        });
    SimController {
        config,
        engine,
        table: None,
    }
}

// The tables of the runs `tools/docs_data.sh` remakes (the ideal-sensor and sensor-noise
// variants of the default sweep, the scans, the whole crossing, the diagnosis sweeps), read
// from what it commits under docs/robustness/data/.

/// Where `tools/docs_data.sh` writes each run's small outputs.
const DATA: &str = "docs/robustness/data";

/// The sensor-noise loop's levels (rad), as the doc's loop writes them and the script names
/// its directories, with the column head the table gives each.
const NOISE_LEVELS: [(&str, &str); 5] = [
    ("0.0", "σ = 0"),
    ("0.0001", "σ = 0.1 mrad"),
    ("0.00025", "σ = 0.25 mrad"),
    ("0.0005", "σ = 0.5 mrad"),
    ("0.001", "σ = 1 mrad"),
];

/// The aggregate.json of the script's run `name`, read with the code's own types.
fn data_aggregate(name: &str) -> Aggregate {
    let path = format!("{DATA}/{name}/aggregate.json");
    serde_json::from_str(&read(&path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The spec that run `name` ran (the sweep's own copy, overrides in place).
fn data_spec(name: &str) -> SweepSpec {
    spec(&format!("{DATA}/{name}/spec.toml"))
}

fn entry_of<'a>(a: &'a Aggregate, entry: &str) -> &'a ControllerAggregate {
    a.controllers
        .iter()
        .find(|c| c.controller == entry)
        .unwrap_or_else(|| panic!("no controller {entry} in that aggregate.json"))
}

/// Checks that run `name` is the default sweep with an ideal-but-for-`noise` sensor: the
/// same samples, seed and controllers, `sensor_noise` constant `noise`, `sensor_bias`
/// constant 0 and every other distribution the default spec's.
fn check_default_with_sensor(name: &str, noise: f64) -> Aggregate {
    let (default, run) = (spec("sweeps/default.toml"), data_spec(name));
    assert_eq!(
        (run.samples, run.seed, &run.controllers, &run.safety),
        (
            default.samples,
            default.seed,
            &default.controllers,
            &default.safety
        ),
        "{name}"
    );
    for (parameter, d) in &default.parameters {
        let constant = |value: f64| Distribution::Constant {
            value: Value::Number(value),
        };
        let expected = match parameter.as_str() {
            "sensor_noise" => constant(noise),
            "sensor_bias" => constant(0.0),
            _ => d.clone(),
        };
        assert_eq!(run.parameters[parameter], expected, "{name}: {parameter}");
    }
    assert_eq!(run.parameters.len(), default.parameters.len(), "{name}");
    let a = data_aggregate(name);
    assert_eq!((a.samples, a.seed), (run.samples, run.seed), "{name}");
    a
}

/// The smallest and the largest of `xs` (the ranges the prose quotes).
fn span(xs: impl IntoIterator<Item = f64>) -> (f64, f64) {
    xs.into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        })
}

/// The label the ideal-sensor and noise tables give a controller's row.
fn row_label(entry: &str, short: &str) -> String {
    if entry == MARGIN {
        format!("{short} (session 10)")
    } else {
        short.to_string()
    }
}

/// The ideal-sensor table, whole rows (its default-sweep columns from the default sweep's
/// aggregate), the prose that reads it, and README's quote of it.
#[test]
fn the_ideal_sensor_table_is_its_runs_aggregate() {
    let ideal = check_default_with_sensor("ideal-sensor", 0.0);
    let mut doc = Doc::open("docs/robustness.md");
    let raw = read("docs/robustness.md");
    let rows = table_rows(&raw, "| controller | p50 mm (ideal sensor) |");
    assert_eq!(rows.len(), CONTROLLERS.len());
    for (entry, short, _) in CONTROLLERS {
        let (i, d) = (entry_of(&ideal, entry), controller(entry));
        doc.says(&format!(
            "| {} | {:.3} | {:.3} | {:.3} | {} % | {} % |",
            row_label(entry, short),
            i.peak_offset_mm.p50,
            i.peak_offset_mm.p99,
            d.peak_offset_mm.p99,
            per_cent(i.limit_crossing_rate),
            per_cent(d.limit_crossing_rate)
        ));
    }
    doc.says(&format!(
        "The rank correlations above name the angle sensor's noise as what drives every working \
         controller's peak. The same {} samples",
        grouped(aggregate().samples)
    ));

    let p99 = |a: &ControllerAggregate| a.peak_offset_mm.p99;
    let (ff, tuned_ff) = (
        entry_of(&ideal, FEEDFORWARD),
        entry_of(&ideal, TUNED_FEEDFORWARD),
    );
    let pid = entry_of(&ideal, PID);
    doc.says(&format!(
        "Its p99 is {:.3} mm, and tuned it is {:.3} mm, {:.0} times below the paper's PID.",
        p99(ff),
        p99(tuned_ff),
        p99(pid) / p99(tuned_ff)
    ));
    let (ratio, tuned_ratio) = (
        p99(controller(FEEDFORWARD)) / p99(ff),
        p99(controller(TUNED_FEEDFORWARD)) / p99(tuned_ff),
    );
    doc.says(&format!(
        "The default sweep's sensor errors multiply its p99 by about {ratio:.0}, and the tuned \
         version's by about {tuned_ratio:.0} ({ratio:.1} and {tuned_ratio:.1} from the two \
         runs' aggregate.json)."
    ));
    // With a clean sensor the feedforward design (tuned) is the best by far.
    let best = ideal
        .controllers
        .iter()
        .min_by(|x, y| p99(x).total_cmp(&p99(y)))
        .unwrap();
    assert_eq!(best.controller, TUNED_FEEDFORWARD);
    doc.says(&format!(
        "With a clean sensor it still loses the swing in {} % of runs",
        per_cent(entry_of(&ideal, FUZZY).limit_crossing_rate)
    ));
    // "The PID halves its p99", and the uncontrolled row is unchanged to every digit.
    assert_eq!((p99(controller(PID)) / p99(pid)).round(), 2.0);
    let none = entry_of(&ideal, NONE);
    assert_eq!(none.peak_offset_mm, controller(NONE).peak_offset_mm);
    assert_eq!(
        none.max_swing_angle_deg,
        controller(NONE).max_swing_angle_deg
    );
    assert_eq!(none.limit_crossings, controller(NONE).limit_crossings);
    // The wind speed drives every controlled design's peak; the printed range of its ρ.
    let winds: Vec<f64> = ideal
        .controllers
        .iter()
        .filter(|c| c.controller != NONE)
        .map(|c| {
            let (parameter, r) = c.strongest_correlations()[0];
            assert_eq!(parameter, "wind_speed", "{}", c.controller);
            r
        })
        .collect();
    let (lo, hi) = span(winds.iter().copied());
    doc.says(&format!(
        "the wind speed drives the peak** (printed ρ {} to {} for every controller)",
        signed(lo),
        signed(hi)
    ));
    doc.finish();

    // README's sentence: the default sweep's p99s against this run's.
    let mut readme = Doc::open("README.md");
    readme.says(&format!(
        "takes the feedforward design's p99 from {:.1} to {} mm (tuned: {:.1} to {} mm)",
        p99(controller(FEEDFORWARD)),
        two_figures(p99(ff)),
        p99(controller(TUNED_FEEDFORWARD)),
        two_figures(p99(tuned_ff))
    ));
    readme.finish();
}

/// The sensor-noise table (one run per level), whole rows, and the bullets that read it.
#[test]
fn the_sensor_noise_table_is_its_runs_aggregates() {
    let runs: Vec<Aggregate> = NOISE_LEVELS
        .iter()
        .map(|(level, _)| {
            check_default_with_sensor(&format!("noise-{level}"), level.parse().unwrap())
        })
        .collect();
    let mut doc = Doc::open("docs/robustness.md");
    let heads: Vec<&str> = NOISE_LEVELS.iter().map(|l| l.1).collect();
    doc.says(&format!("| controller | {} |", heads.join(" | ")));
    for (entry, short, _) in CONTROLLERS {
        let cells: Vec<String> = runs
            .iter()
            .map(|a| {
                let c = entry_of(a, entry);
                format!(
                    "{:.3} ({} %)",
                    c.peak_offset_mm.p99,
                    per_cent(c.limit_crossing_rate)
                )
            })
            .collect();
        doc.says(&format!(
            "| {} | {} |",
            row_label(entry, short),
            cells.join(" | ")
        ));
    }

    let p99 = |level: usize, entry: &str| entry_of(&runs[level], entry).peak_offset_mm.p99;
    let rate = |level: usize, entry: &str| entry_of(&runs[level], entry).limit_crossing_rate;
    let noisy = 1..NOISE_LEVELS.len();
    // The margin design below the paper's PID at every level; the tuned fuzzy PID below the
    // margin design from 0.1 mrad on, by the quoted range.
    for level in 0..NOISE_LEVELS.len() {
        assert!(p99(level, MARGIN) < p99(level, PID), "level {level}");
    }
    let leads: Vec<f64> = noisy
        .clone()
        .map(|l| {
            assert!(p99(l, TUNED_FUZZY) < p99(l, MARGIN), "level {l}");
            (1.0 - p99(l, TUNED_FUZZY) / p99(l, MARGIN)) * 100.0
        })
        .collect();
    let (lo, hi) = span(leads.iter().copied());
    doc.says(&format!(
        "the tuned fuzzy PID's is lower from 0.1 mrad on, by {lo:.0}–{hi:.0} %"
    ));
    // The paper's fuzzy PID loses every run from 0.1 mrad on; the untuned feedforward crosses
    // the limit from 0.25 mrad, not before.
    for l in noisy.clone() {
        assert_eq!(rate(l, FUZZY), 1.0, "level {l}");
    }
    for l in 0..NOISE_LEVELS.len() {
        assert_eq!(rate(l, FEEDFORWARD) > 0.0, l >= 2, "level {l}");
    }
    // The tuned feedforward is the best design up to 0.1 mrad, the tuned fuzzy PID better from
    // 0.25 mrad on.
    let best = |level: usize| {
        runs[level]
            .controllers
            .iter()
            .min_by(|x, y| x.peak_offset_mm.p99.total_cmp(&y.peak_offset_mm.p99))
            .unwrap()
            .controller
            .as_str()
    };
    assert_eq!((best(0), best(1)), (TUNED_FEEDFORWARD, TUNED_FEEDFORWARD));
    for l in 2..NOISE_LEVELS.len() {
        assert!(p99(l, TUNED_FUZZY) < p99(l, TUNED_FEEDFORWARD), "level {l}");
    }
    doc.says(&format!(
        "**Tuned, it is the best design up to 0.1 mrad** ({:.3} mm). From 0.25 mrad on, the tuned \
         fuzzy PID is better: {:.3} against {:.3} mm at 0.25 mrad, and {:.3} against {:.3} mm at \
         1 mrad.",
        p99(1, TUNED_FEEDFORWARD),
        p99(2, TUNED_FUZZY),
        p99(2, TUNED_FEEDFORWARD),
        p99(4, TUNED_FUZZY),
        p99(4, TUNED_FEEDFORWARD)
    ));
    for l in 0..=2 {
        assert_eq!(format!("{:.0}", p99(l, PID)), "1", "level {l}");
    }
    doc.says(&format!(
        "p99 ≈ 1 mm up to 0.25 mrad, {:.1} mm at 1 mrad.",
        p99(4, PID)
    ));
    doc.says(&format!(
        "{:.2} mm at 0.1 mrad against {:.2} mm at 0.",
        p99(1, TUNED_FUZZY),
        p99(0, TUNED_FUZZY)
    ));
    assert!(p99(1, TUNED_FUZZY) < p99(0, TUNED_FUZZY));
    doc.finish();
}

/// One row of an `antisway scan`'s scan.json: the key values, the controller, its peak.
#[derive(serde::Deserialize)]
struct ScanRow {
    values: Vec<String>,
    controller: String,
    peak_offset_mm: f64,
}

#[derive(serde::Deserialize)]
struct Scan {
    params: Vec<String>,
    rows: Vec<ScanRow>,
}

impl Scan {
    /// The script's scan `name`, its scan.csv checked to be the same run's (the peak column
    /// at its six decimals).
    fn read(name: &str) -> Scan {
        let path = format!("{DATA}/{name}/scan.json");
        let scan: Scan =
            serde_json::from_str(&read(&path)).unwrap_or_else(|e| panic!("{path}: {e}"));
        let csv_path = workspace_root().join(format!("{DATA}/{name}/scan.csv"));
        let mut csv = csv::Reader::from_path(&csv_path).unwrap();
        let header = csv.headers().unwrap().clone();
        let peak = header.iter().position(|h| h == "peak_offset_mm").unwrap();
        let records: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
        assert_eq!(records.len(), scan.rows.len(), "{name}");
        for (record, row) in records.iter().zip(&scan.rows) {
            let keys = scan.params.len();
            assert_eq!(record.iter().take(keys).collect::<Vec<_>>(), row.values);
            assert_eq!(&record[keys], row.controller);
            assert_eq!(record[peak], format!("{:.6}", row.peak_offset_mm), "{name}");
        }
        scan
    }

    /// The key's values in the scan's order (the first key's vary slowest).
    fn values(&self, key: usize) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !v.contains(&r.values[key].as_str()) {
                v.push(&r.values[key]);
            }
        }
        v
    }

    fn controllers(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !v.contains(&r.controller.as_str()) {
                v.push(&r.controller);
            }
        }
        v
    }

    fn peak(&self, values: &[&str], controller: &str) -> f64 {
        self.rows
            .iter()
            .find(|r| r.controller == controller && r.values == values)
            .unwrap_or_else(|| panic!("no row {values:?} {controller}"))
            .peak_offset_mm
    }
}

/// The latency scan's printed table, the gain scan's peaks and the latency × wind grid, as
/// `antisway scan` prints them (the doc squeezes the columns' padding away).
#[test]
fn the_scan_tables_are_their_scans() {
    let mut doc = Doc::open("docs/robustness.md");
    let scan = Scan::read("scan-latency");
    let (latencies, names) = (scan.values(0), scan.controllers());
    let mut block = format!(
        "peak |δ| (mm) against {0}, {1} values × {2} controllers: {0} {3}",
        scan.params[0],
        latencies.len(),
        names.len(),
        names.join(" ")
    );
    for l in &latencies {
        block.push_str(&format!(" {l}"));
        for n in &names {
            block.push_str(&format!(" {:.3}", scan.peak(&[l], n)));
        }
    }
    doc.says(&block);
    doc.says(&format!(
        "({} crossings in under half a second",
        scan.rows.len()
    ));
    // The feedforward fuzzy PID and ADRC lose their lead between 5 and 10 ms.
    for n in ["feedforward-fuzzy-pid", "adrc"] {
        assert!(
            scan.peak(&["0.005"], n) < scan.peak(&["0.005"], "pid"),
            "{n}"
        );
        assert!(
            scan.peak(&["0.010"], n) > scan.peak(&["0.010"], "pid"),
            "{n}"
        );
    }

    let gains = Scan::read("scan-pid-ki");
    let peaks: Vec<String> = gains
        .values(0)
        .iter()
        .map(|v| format!("{:.3}", gains.peak(&[v], "pid")))
        .collect();
    let (last, rest) = peaks.split_last().unwrap();
    doc.says(&format!(
        "--param {}={}` gives {} and {last} mm",
        gains.params[0],
        gains.values(0).join(","),
        rest.join(", ")
    ));

    let grid = Scan::read("scan-latency-wind");
    let (down, across, names) = (grid.values(0), grid.values(1), grid.controllers());
    let (k1, k2) = (&grid.params[0], &grid.params[1]);
    doc.says(&format!(
        "peak |δ| (mm) over {k1} × {k2}, {} × {} values × {} controllers:",
        down.len(),
        across.len(),
        names.len()
    ));
    for n in &names {
        let mut block = format!("{n}: {k1} down, {k2} across {}", across.join(" "));
        for a in &down {
            block.push_str(&format!(" {a}"));
            for b in &across {
                block.push_str(&format!(" {:.3}", grid.peak(&[a, b], n)));
            }
        }
        doc.says(&block);
    }
    // ADRC against the PID: how many times smaller without latency, larger from 10 ms on.
    let (lo, hi) = span(
        across
            .iter()
            .map(|b| grid.peak(&[down[0], b], "pid") / grid.peak(&[down[0], b], "adrc")),
    );
    let late = down.iter().filter(|a| a.parse::<f64>().unwrap() >= 0.01);
    let (late_lo, late_hi) = span(late.flat_map(|a| {
        across
            .iter()
            .map(|b| grid.peak(&[a, b], "adrc") / grid.peak(&[a, b], "pid"))
            .collect::<Vec<_>>()
    }));
    doc.says(&format!(
        "Without latency ADRC's peak is about {lo:.0}–{hi:.0} times smaller than the PID's at \
         every wind force; from 10 ms of latency it is {late_lo:.0}–{late_hi:.0} times larger, \
         whatever the wind."
    ));
    doc.finish();
}

/// The whole crossing's two tables (the sweep's and its phases'), and their prose.
#[test]
fn the_whole_crossings_tables_are_its_runs_aggregate() {
    let (full, s) = (
        data_aggregate("full-crossing"),
        spec("sweeps/full_crossing.toml"),
    );
    // The committed run is the shipped spec's, unchanged.
    assert_eq!(data_spec("full-crossing"), s);
    assert_eq!((full.samples, full.seed), (s.samples, s.seed));
    let mut doc = Doc::open("docs/robustness.md");
    for c in &full.controllers {
        doc.says(&table_row(&format!("`{}`", c.controller), c));
    }
    doc.says(&format!(
        "\"{} runs ({} samples × {} controllers)",
        full.samples * full.controllers.len() as u64,
        full.samples,
        full.controllers.len()
    ));
    // "The ranking is the default sweep's" (by p99).
    let ranking = |a: &Aggregate| {
        let mut r: Vec<(String, f64)> = a
            .controllers
            .iter()
            .filter(|c| {
                full.controllers
                    .iter()
                    .any(|f| f.controller == c.controller)
            })
            .map(|c| (c.controller.clone(), c.peak_offset_mm.p99))
            .collect();
        r.sort_by(|x, y| x.1.total_cmp(&y.1));
        r.into_iter().map(|x| x.0).collect::<Vec<_>>()
    };
    assert_eq!(ranking(&full), ranking(aggregate()));

    for (i, c) in full.controllers.iter().enumerate() {
        let p = c.phases.as_ref().expect("a whole crossing has phases");
        let (rear, fore) = (
            &p.rear_phase_peak_offset_mm,
            &p.forearm_phase_peak_offset_mm,
        );
        // The first row counts "of N", the others the bare number.
        let peaking = if i == 0 {
            format!("{} of {}", p.runs_peaking_in_forearm_phase, full.samples)
        } else {
            p.runs_peaking_in_forearm_phase.to_string()
        };
        doc.says(&format!(
            "| `{}` | {:.3} / {:.3} | {:.3} / {:.3} | {peaking} |",
            c.controller, rear.p50, rear.p99, fore.p50, fore.p99
        ));
        // Every controlled design has its worst runs in the rear arm's crossing.
        if c.controller != NONE {
            assert!(rear.p99 > fore.p99, "{}", c.controller);
        }
    }
    let ff = entry_of(&full, FEEDFORWARD);
    doc.says(&format!(
        "the untuned feedforward design's {:.0} % of limit crossings all but vanish in the \
         forearm's (p99 {:.2} mm)",
        ff.limit_crossing_rate * 100.0,
        ff.phases.as_ref().unwrap().forearm_phase_peak_offset_mm.p99
    ));
    doc.finish();
}

/// The diagnosis of the feedforward fuzzy PID: one factor of the default sweep at a time
/// (`sweeps/diagnose/factor_*.toml`), the variants on the noise and bias factors, and
/// `variants.toml` on the default distributions.
#[test]
fn the_diagnosis_numbers_are_its_runs_aggregates() {
    let factor = |name: &str| {
        let run = format!("diagnose-factor_{name}");
        assert_eq!(
            data_spec(&run),
            spec(&format!("sweeps/diagnose/factor_{name}.toml")),
            "{run} is not the shipped spec's run"
        );
        data_aggregate(&run)
    };
    let p99 = |a: &Aggregate, entry: &str| entry_of(a, entry).peak_offset_mm.p99;
    let mut doc = Doc::open("docs/robustness.md");
    // The plant's factors: PID / feedforward, and how many times better the feedforward is.
    let mut ratios = Vec::new();
    let mut cells = Vec::new();
    for (name, label) in [
        ("payload", "payload"),
        ("friction", "friction"),
        ("wind", "wind"),
    ] {
        let a = factor(name);
        let (pid, ff) = (p99(&a, PID), p99(&a, FEEDFORWARD));
        ratios.push(pid / ff);
        cells.push(format!("{label} {pid:.3} / {ff:.3} mm"));
    }
    let (lo, hi) = span(ratios.iter().copied());
    doc.says(&format!(
        "peak |δ|, PID / feedforward): {} — the feedforward is {lo:.0}–{hi:.0}× better on \
         everything the plant does",
        cells.join(", ")
    ));
    let (noise, bias) = (factor("sensor_noise"), factor("sensor_bias"));
    let ff_noise = entry_of(&noise, FEEDFORWARD);
    doc.says(&format!(
        "but sensor noise U(0, 1) mrad {:.3} / {:.3} mm ({} % crossings) and sensor bias N(0, \
         0.5) mrad {:.3} / {:.3} mm (one run at −1.5 mrad peaks at {:.1} mm)",
        p99(&noise, PID),
        ff_noise.peak_offset_mm.p99,
        per_cent(ff_noise.limit_crossing_rate),
        p99(&bias, PID),
        p99(&bias, FEEDFORWARD),
        entry_of(&bias, FEEDFORWARD).peak_offset_mm.max
    ));
    let no_dkp = entry_of(&noise, "ff_no_dkp.toml");
    doc.says(&format!(
        "observer off {:.1} mm, derivative filter 4× slower {:.1} mm — not those; **ΔKp switched \
         off (`correction_gains = [0, 1, 1]`) {:.1} mm, {} crossings**, no schedule at all {:.1} \
         mm, ec scaled by 0.2 {:.1} mm; on the bias factor ΔKp off removes the outlier too \
         ({:.2} mm)",
        p99(&noise, "ff_no_observer.toml"),
        p99(&noise, "ff_slow_derivative.toml"),
        no_dkp.peak_offset_mm.p99,
        no_dkp.limit_crossings,
        p99(&noise, "ff_pid_only.toml"),
        p99(&noise, "ff_small_ec.toml"),
        p99(&bias, "ff_no_dkp.toml")
    ));
    // "Removes the outlier": its largest peak is within the safety limit.
    assert!(entry_of(&bias, "ff_no_dkp.toml").peak_offset_mm.max < bias.safety.max_peak_offset_mm);
    // The worst sample of the noise factor, which the example reruns: the sweep's largest peak.
    doc.says(&format!(
        "→ peak |δ| {:.3} mm (the sweep's value)",
        ff_noise.peak_offset_mm.max
    ));

    let variants = data_aggregate("diagnose-variants");
    assert_eq!(
        data_spec("diagnose-variants"),
        spec("sweeps/diagnose/variants.toml")
    );
    doc.says(&format!(
        "(`sweeps/diagnose/variants.toml`, {} samples, p99): PID {:.2}, feedforward {:.1}, ΔKp \
         off {:.2}, ec × 0.2 {:.2}, no schedule {:.2} mm.",
        variants.samples,
        p99(&variants, PID),
        p99(&variants, FEEDFORWARD),
        p99(&variants, "ff_no_dkp.toml"),
        p99(&variants, "ff_small_ec.toml"),
        p99(&variants, "ff_pid_only.toml")
    ));
    doc.says(&format!(
        "it improved the shipped file's p99 of {:.3} mm and {:.0} % limit crossings",
        p99(&variants, FEEDFORWARD),
        entry_of(&variants, FEEDFORWARD).limit_crossing_rate * 100.0
    ));
    doc.says(&format!(
        "far from the tuned file's {:.3} mm",
        p99(&variants, "../tuned/tuned_feedforward_fuzzy_pid.toml")
    ));
    doc.finish();
}
