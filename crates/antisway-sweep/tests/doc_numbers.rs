//! docs/robustness.md, docs/cluster.md and README.md's sweep paragraph ("Over 1 000 sampled
//! crossings…") quote the default sweep (`antisway sweep sweeps/default.toml`): this test reads
//! each number from the sweep's committed `docs/robustness/aggregate.json` (and the two
//! `optimize` runs' `sweeps/tuned/optimize*.json`, the specs, the fuzzy tables, the spec
//! checks' bounds), formats it at the doc's precision and checks that the doc says it — so a
//! sweep re-run that moves a number cannot leave a doc stale.
//!
//! The committed JSON is itself checked to be what `antisway sweep sweeps/default.toml` writes
//! now, by the CLI's test `the_default_sweep_writes_the_committed_aggregate` (sweep_cli.rs).
//!
//! Not checked here: the tables of other sweeps (the ideal-sensor and sensor-noise variants,
//! the whole crossing, the diagnosis factors, the 10 000-sample run), `antisway scan` and
//! `analyze` figures, and timings; the ideal-sensor table's default-sweep columns are.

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
    aggregate()
        .controllers
        .iter()
        .find(|c| c.controller == entry)
        .unwrap_or_else(|| panic!("no controller {entry} in aggregate.json"))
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

/// The main table, one quote a row: p50, p95, p99 and max of peak |δ| and the limit-crossing
/// rate with its Wilson interval.
#[test]
fn the_default_sweeps_table_is_aggregate_json() {
    let mut doc = Doc::open("docs/robustness.md");
    for (entry, _, description) in CONTROLLERS {
        let c = controller(entry);
        let q = &c.peak_offset_mm;
        let [lo, hi] = c.limit_crossing_rate_ci95;
        doc.says(&format!(
            "| `{entry}` {description} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} % [{:.1}, {:.1}] |",
            q.p50,
            q.p95,
            q.p99,
            q.max,
            c.limit_crossing_rate * 100.0,
            lo * 100.0,
            hi * 100.0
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

/// The ideal-sensor table's two default-sweep columns (its other columns are another run's),
/// and README's sweep paragraph.
#[test]
fn the_ideal_sensor_tables_default_columns_and_the_readme_are_aggregate_json() {
    let raw = read("docs/robustness.md");
    let rows = table_rows(&raw, "| controller | p50 mm (ideal sensor) |");
    assert_eq!(rows.len(), CONTROLLERS.len());
    let mut doc = Doc::open("docs/robustness.md");
    let mut ideal_p99 = Vec::new();
    for ((entry, short, _), row) in CONTROLLERS.iter().zip(&rows) {
        assert!(row[0].starts_with(short), "row {row:?} is not {short}'s");
        let c = controller(entry);
        // The doc's own ideal-sensor cells, the sweep's p99 and crossing rate.
        doc.says(&format!(
            "| {} | {} | {} | {:.3} | {} | {} % |",
            row[0],
            row[1],
            row[2],
            c.peak_offset_mm.p99,
            row[4],
            per_cent(c.limit_crossing_rate)
        ));
        ideal_p99.push(row[2].parse::<f64>().unwrap());
    }
    doc.says(&format!(
        "The rank correlations above name the angle sensor's noise as what drives every working \
         controller's peak. The same {} samples",
        grouped(aggregate().samples)
    ));
    doc.finish();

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
    let (lo, hi) = noise
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
            (l.min(*r), h.max(*r))
        });
    readme.says(&format!(
        "(Spearman's ρ {} to {}, printed by the sweep",
        signed(lo),
        signed(hi)
    ));
    // The ideal-sensor p99s are robustness.md's (another run); the default ones the sweep's.
    let index = |entry: &str| CONTROLLERS.iter().position(|c| c.0 == entry).unwrap();
    readme.says(&format!(
        "takes the feedforward design's p99 from {:.1} to {} mm (tuned: {:.1} to {} mm)",
        controller(FEEDFORWARD).peak_offset_mm.p99,
        two_figures(ideal_p99[index(FEEDFORWARD)]),
        controller(TUNED_FEEDFORWARD).peak_offset_mm.p99,
        two_figures(ideal_p99[index(TUNED_FEEDFORWARD)])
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
