//! The figures of `reproduce`: analogues of the paper's Fig. 5–7, 10, 11, 15–17, a bar
//! chart of peak |δ|, and our controllers' curves. PNG + SVG via `antisway-plot`.
use std::path::{Path, PathBuf};

use antisway_control::config::ControllerKind;
use antisway_fuzzy::Engine;
use antisway_plot::{save, BarChart, BarGroup, LineChart, Panel, Series, Stacked, Surface};

use crate::cases::{Case, Study, WindCase, PAPER_CASES};
use crate::reproduce::{Reproduction, RunRecord};
use crate::ExperimentError;

const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Every n-th sample is plotted (41 k samples per run are more than a figure shows).
const DECIMATE: usize = 20;

fn series(r: &RunRecord, name: &str, f: impl Fn(&antisway_sim::Sample) -> f64) -> Series {
    let pts = r
        .trace
        .as_deref()
        .unwrap_or(&[])
        .iter()
        .step_by(DECIMATE)
        .map(|s| (s.time, f(s)))
        .collect();
    Series::line(name, pts)
}

fn offset(r: &RunRecord, name: &str) -> Series {
    series(r, name, |s| s.body_offset * 1e3)
}

fn case(study: Study, wind: WindCase) -> Case {
    *PAPER_CASES
        .iter()
        .find(|c| c.study == study && c.wind == wind)
        .expect("paper case")
}

/// Whether a run kept the swing in hand (its peak below the uncontrolled one's fifth).
fn stable(rep: &Reproduction, r: &RunRecord) -> bool {
    let none = rep
        .find_kind(&r.case, ControllerKind::None)
        .map_or(f64::INFINITY, |n| n.summary.peak_offset_mm);
    r.summary.peak_offset_mm < 0.2 * none
}

/// The stable runs of `kinds` in a case (diverged runs get their own figure, so they
/// do not flatten the others to a line).
fn runs_of<'a>(rep: &'a Reproduction, c: &Case, kinds: &[ControllerKind]) -> Vec<&'a RunRecord> {
    rep.runs
        .iter()
        .filter(|r| r.case == *c && kinds.contains(&r.controller.kind) && stable(rep, r))
        .collect()
}

/// Which fuzzy-PID variants a figure of `case` shows, and which of them it leaves out
/// because they lost the swing (they are in fig11_16_diverged): for the title, since the
/// legend alone hides that the "fuzzy PID" drawn may be the gains-≥0 variant.
fn fuzzy_variants(rep: &Reproduction, case: &Case, runs: &[&RunRecord]) -> String {
    let shown: Vec<&str> = runs
        .iter()
        .filter(|r| r.controller.kind == ControllerKind::FuzzyPid)
        .map(|r| r.label())
        .collect();
    let mut t = if shown.is_empty() {
        "no fuzzy PID kept the swing".to_string()
    } else {
        format!("fuzzy PID drawn: {}", shown.join(", "))
    };
    t.push_str(&lost_note(rep, case));
    t
}

/// "; N variants diverged (fig11_16_diverged)" for the fuzzy PIDs that lost the swing in `case`.
fn lost_note(rep: &Reproduction, case: &Case) -> String {
    let lost: Vec<&str> = rep
        .runs
        .iter()
        .filter(|r| {
            r.case == *case && r.controller.kind == ControllerKind::FuzzyPid && !stable(rep, r)
        })
        .map(|r| r.label())
        .collect();
    match lost.as_slice() {
        [] => String::new(),
        [one] => format!("; {one} diverged (fig11_16_diverged)"),
        more => format!("; {} variants diverged (fig11_16_diverged)", more.len()),
    }
}

/// Widens a panel's y range upwards so the legend (top right, one line per series) sits
/// above the curves instead of on them.
fn legend_room(mut p: Panel) -> Panel {
    let (lo, hi) = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|&(_, y)| y))
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    if lo < hi {
        // About 22 px per legend line on a ~320 px plot area; keep the data below it.
        let free = (0.07 * p.series.len() as f64).min(0.6);
        let span = (hi - lo) * 1.05;
        p.y_range = Some((lo - 0.025 * (hi - lo), lo + span / (1.0 - free)));
    }
    p
}

/// δ, θ1, θ5 panels for several runs of one case.
fn three_panels(title: String, runs: &[&RunRecord]) -> Stacked {
    let mut d = Panel::new("body offset δ (mm)");
    let mut t1 = Panel::new("forearm pitch θ1 (°)");
    let mut t5 = Panel::new("rear-arm pitch θ5 (°)");
    for r in runs {
        d = d.with(offset(r, r.label()));
        t1 = t1.with(series(r, r.label(), |s| s.forearm_pitch * DEG));
    }
    if let Some(r) = runs.first() {
        t5 = t5.with(series(r, "plan", |s| s.rear_pitch * DEG));
    }
    Stacked {
        x_log: false,
        title,
        x_label: "time (s)".into(),
        panels: vec![d, t1, t5],
        // Wide enough for a title naming the fuzzy-PID variants.
        size: Some((1300, 960)),
    }
}

/// Writes every figure into `dir`; returns the stems written.
pub fn write_figures(
    rep: &Reproduction,
    dir: &Path,
    schedule: Option<&Engine>,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let mut written = Vec::new();
    let mut put = |fig: antisway_plot::Figure, stem: &str| -> Result<(), ExperimentError> {
        let p = dir.join(stem);
        save(&fig, &p)?;
        written.push(p);
        Ok(())
    };
    let paper_kinds = [ControllerKind::Pid, ControllerKind::FuzzyPid];
    let ours = [ControllerKind::FeedforwardFuzzyPid, ControllerKind::Adrc];

    // Fig. 10: θ5 and δ without control, three winds.
    let sim_none: Vec<&RunRecord> = [WindCase::None, WindCase::Tail, WindCase::Head]
        .iter()
        .filter_map(|&w| rep.find_kind(&case(Study::Simulation, w), ControllerKind::None))
        .collect();
    if !sim_none.is_empty() {
        let mut d = Panel::new("body offset δ (mm)");
        for r in &sim_none {
            d = d.with(offset(r, &format!("wind: {}", r.case.wind.name())));
        }
        let t5 = Panel::new("rear-arm pitch θ5 (°)")
            .with(series(sim_none[0], "plan", |s| s.rear_pitch * DEG));
        put(
            Stacked {
                x_log: false,
                title: "Fig. 10 analogue: no control, no wind / tailwind / headwind (simulation)"
                    .into(),
                x_label: "time (s)".into(),
                panels: vec![d, t5],
                size: None,
            }
            .into(),
            "fig10_no_control",
        )?;
    }
    // Fig. 11: δ, θ1, θ5 under PID and fuzzy PID, calm and tailwind.
    for (w, tag) in [
        (WindCase::None, "a_c_calm"),
        (WindCase::Tail, "b_d_tailwind"),
    ] {
        let runs = runs_of(rep, &case(Study::Simulation, w), &paper_kinds);
        if !runs.is_empty() {
            put(
                three_panels(
                    format!(
                        "Fig. 11 analogue, {} (simulation): {}",
                        w.name(),
                        fuzzy_variants(rep, &case(Study::Simulation, w), &runs)
                    ),
                    &runs,
                )
                .into(),
                &format!("fig11{tag}"),
            )?;
        }
    }
    // The runs that lost the swing, with θ1 (they hit the joint's stops).
    let diverged: Vec<&RunRecord> = rep
        .runs
        .iter()
        .filter(|r| r.controller.kind != ControllerKind::None && !stable(rep, r))
        .collect();
    if !diverged.is_empty() {
        let mut d = Panel::new("body offset δ (mm)");
        let mut t1 = Panel::new("forearm pitch θ1 (°)");
        for r in &diverged {
            let name = format!(
                "{}, {} {}",
                r.label(),
                r.case.study.name(),
                r.case.wind.name()
            );
            d = d.with(offset(r, &name));
            // Same colour order as the δ panel; one legend (on δ) is enough.
            t1 = t1.with(series(r, "", |s| s.forearm_pitch * DEG));
        }
        let d = legend_room(d);
        put(
            Stacked {
                x_log: false,
                title: "Fig. 11/16 companions: the runs that lose the swing (fuzzy PID variants)"
                    .into(),
                x_label: "time (s)".into(),
                panels: vec![d, t1],
                size: Some((1200, 800)),
            }
            .into(),
            "fig11_16_diverged",
        )?;
    }
    // Fig. 15: the prototype-like crossing without control, calm and fans.
    let proto_none: Vec<&RunRecord> = [WindCase::None, WindCase::Fans]
        .iter()
        .filter_map(|&w| rep.find_kind(&case(Study::Prototype, w), ControllerKind::None))
        .collect();
    if !proto_none.is_empty() {
        let mut d = Panel::new("body offset δ (mm)");
        for r in &proto_none {
            d = d.with(offset(r, &format!("wind: {}", r.case.wind.name())));
        }
        let fr =
            Panel::new("friction torque (N·m)")
                .with(series(proto_none[0], "wheel–line", |s| s.friction_torque));
        put(
            Stacked {
                x_log: false,
                title: "Fig. 15 analogue: prototype-like crossing without control (calm, fans)"
                    .into(),
                x_label: "time (s)".into(),
                panels: vec![d, fr],
                size: None,
            }
            .into(),
            "fig15_prototype_no_control",
        )?;
    }
    // Fig. 16: δ, θ1, θ5 under PID and fuzzy PID on the prototype-like plant.
    for (w, tag) in [(WindCase::None, "a_c_calm"), (WindCase::Fans, "b_d_fans")] {
        let runs = runs_of(rep, &case(Study::Prototype, w), &paper_kinds);
        if !runs.is_empty() {
            put(
                three_panels(
                    format!(
                        "Fig. 16 analogue, {} (prototype-like): {}",
                        w.name(),
                        fuzzy_variants(rep, &case(Study::Prototype, w), &runs)
                    ),
                    &runs,
                )
                .into(),
                &format!("fig16{tag}"),
            )?;
        }
    }
    // Fig. 17: body offset before and after control (prototype-like, fans).
    let c = case(Study::Prototype, WindCase::Fans);
    let before = rep.find_kind(&c, ControllerKind::None);
    let after = rep.runs.iter().find(|r| {
        r.case == c
            && r.controller.kind == ControllerKind::FuzzyPid
            && r.summary.peak_offset_mm < before.map_or(f64::MAX, |b| b.summary.peak_offset_mm)
    });
    if let (Some(b), Some(a)) = (before, after) {
        let mut fig = LineChart::new(
            format!(
                "Fig. 17 analogue, prototype-like, fans: no control / `{}`{}",
                a.label(),
                lost_note(rep, &c)
            ),
            "time (s)",
            "body offset δ (mm)",
        )
        .with(offset(b, "no control"))
        .with(offset(a, a.label()));
        // Wider than the default, for a title naming the controller and the diverged variants.
        fig.size = Some((1300, 600));
        put(fig.into(), "fig17_before_after")?;
    }
    // Ours against the stable fuzzy PID: tailwind and fans.
    for (c, tag) in [
        (case(Study::Simulation, WindCase::Tail), "tailwind"),
        (case(Study::Prototype, WindCase::Fans), "prototype_fans"),
    ] {
        let mut runs: Vec<&RunRecord> = rep
            .runs
            .iter()
            .filter(|r| {
                r.case == c
                    && (ours.contains(&r.controller.kind)
                        || r.controller.kind == ControllerKind::Pid
                        || (r.controller.kind == ControllerKind::FuzzyPid && stable(rep, r)))
            })
            .collect();
        runs.sort_by_key(|r| ours.contains(&r.controller.kind));
        if !runs.is_empty() {
            put(
                three_panels(
                    format!(
                        "Ours vs the paper's (stable) controllers, {} {}",
                        c.study.name(),
                        c.wind.name()
                    ),
                    &runs,
                )
                .into(),
                &format!("ours_{tag}"),
            )?;
        }
    }
    // Bar chart: peak |δ| per controller and case, log scale (mm span 4 decades).
    let mut categories: Vec<String> = rep
        .cases
        .iter()
        .map(|c| format!("{} / {}", c.study.name(), c.wind.name()))
        .collect();
    // An empty last slot: the legend (always top right in antisway-plot) sits there
    // instead of on the last case's bars.
    categories.push(String::new());
    let groups: Vec<BarGroup> = rep
        .controllers
        .iter()
        .map(|k| BarGroup {
            name: k.display_name().to_string(),
            values: rep
                .cases
                .iter()
                .map(|c| {
                    // In µm, so every real peak (≥ 10 µm here) is an upward bar; below
                    // 0.1 µm the bar stops at −1.
                    rep.find(c, k.display_name()).map_or(f64::NAN, |r| {
                        (r.summary.peak_offset_mm * 1e3).max(0.1).log10()
                    })
                })
                .chain([f64::NAN])
                .collect(),
        })
        .collect();
    put(
        BarChart {
            title: "Peak body offset per controller and wind (Fig. 10/11/16 peaks; log scale)"
                .into(),
            y_label: "log10(peak |δ| / 1 µm)".into(),
            categories,
            groups,
            size: Some((1400, 700)),
        }
        .into(),
        "bar_peak_offset",
    )?;
    // Fig. 5–7: the fuzzy schedule's membership functions and surfaces.
    if let Some(engine) = schedule {
        fuzzy_figures(engine, &mut put)?;
    }
    Ok(written)
}

fn term_series(terms: &[antisway_fuzzy::Term], lo: f64, hi: f64) -> Vec<Series> {
    terms
        .iter()
        .map(|t| {
            let pts = (0..=400)
                .map(|i| {
                    let x = lo + (hi - lo) * i as f64 / 400.0;
                    (x, t.membership.eval(x))
                })
                .collect();
            Series::line(t.name.clone(), pts)
        })
        .collect()
}

fn fuzzy_figures(
    engine: &Engine,
    put: &mut impl FnMut(antisway_plot::Figure, &str) -> Result<(), ExperimentError>,
) -> Result<(), ExperimentError> {
    let units_in = ["e (mm)", "ec (mm/s)"];
    let mut panels = Vec::new();
    for (v, unit) in engine.inputs().iter().zip(units_in) {
        let mut p = Panel::new(format!("membership μ of {unit}"));
        p.series = term_series(&v.terms, v.minimum, v.maximum);
        panels.push((p, unit, v.minimum, v.maximum));
    }
    for (i, (p, unit, lo, hi)) in panels.into_iter().enumerate() {
        let mut c = LineChart::new(
            format!("Fig. 5 analogue: input membership functions of {unit}"),
            unit,
            "membership μ",
        );
        c.series = p.series;
        c.x_range = Some((lo, hi));
        put(c.into(), &format!("fig5_inputs_{}", ["e", "ec"][i]))?;
    }
    let names = ["ΔKp", "ΔKi", "ΔKd"];
    let units = ["rad/s per mm", "rad/s per mm·s", "rad/s per mm/s"];
    for (k, v) in engine.outputs().iter().enumerate().take(3) {
        let mut c = LineChart::new(
            format!(
                "Fig. 6 analogue: output membership functions of {}",
                names[k]
            ),
            format!("{} ({})", names[k], units[k]),
            "membership μ",
        );
        c.series = term_series(&v.terms, v.minimum, v.maximum);
        c.x_range = Some((v.minimum, v.maximum));
        put(c.into(), &format!("fig6_output_{}", slug_ascii(names[k])))?;
    }
    let (e, ec) = (&engine.inputs()[0], &engine.inputs()[1]);
    let n = 61;
    let xs: Vec<f64> = (0..n)
        .map(|i| e.minimum + (e.maximum - e.minimum) * i as f64 / (n - 1) as f64)
        .collect();
    let ys: Vec<f64> = (0..n)
        .map(|i| ec.minimum + (ec.maximum - ec.minimum) * i as f64 / (n - 1) as f64)
        .collect();
    let mut z = vec![vec![vec![0.0; n]; n]; 3];
    for (j, &y) in ys.iter().enumerate() {
        for (i, &x) in xs.iter().enumerate() {
            let (out, _) = engine
                .eval(&[x, y])
                .map_err(|e| ExperimentError::Invalid(e.to_string()))?;
            for k in 0..3 {
                z[k][j][i] = out[k];
            }
        }
    }
    for (k, zk) in z.into_iter().enumerate() {
        put(
            Surface {
                title: format!(
                    "Fig. 7{} analogue: surface of {}",
                    ["a", "b", "c"][k],
                    names[k]
                ),
                x_label: "e (mm)".into(),
                y_label: "ec (mm/s)".into(),
                z_label: format!("{} ({})", names[k], units[k]),
                x: xs.clone(),
                y: ys.clone(),
                z: zk,
                overlay: Vec::new(),
                size: None,
            }
            .into(),
            &format!(
                "fig7{}_surface_{}",
                ["a", "b", "c"][k],
                slug_ascii(names[k])
            ),
        )?;
    }
    Ok(())
}

fn slug_ascii(s: &str) -> String {
    s.replace('Δ', "d").to_lowercase()
}
