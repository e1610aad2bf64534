use antisway_plot::*;
#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

fn sine(phase: f64) -> Vec<(f64, f64)> {
    (0..=200)
        .map(|i| {
            let t = i as f64 * 0.2;
            (t, (t * 0.5 + phase).sin() * 40.0)
        })
        .collect()
}

fn check(fig: Figure, name: &str, must_contain: &[&str]) {
    // A directory per figure: tests run in parallel, and each removes its own.
    let dir = TmpPath::dir("plot-test", name);
    let [png, svg] = save(&fig, dir.join(name)).unwrap();
    assert!(
        std::fs::metadata(&png).unwrap().len() > 5_000,
        "{png:?} too small"
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    for s in must_contain {
        assert!(text.contains(s), "{svg:?} lacks `{s}`");
    }
}

#[test]
fn every_kind_renders_with_labels() {
    let line = LineChart::new("Body offset δ", "time (s)", "δ (mm)")
        .with(Series::line("no control", sine(0.0)))
        .with(Series::dashed("PID", sine(1.0)))
        .with(Series::step("fuzzy PID", sine(2.0)));
    check(
        line.into(),
        "line",
        &["Body offset δ", "time (s)", "fuzzy PID"],
    );

    let stacked = Stacked {
        x_log: false,
        title: "Crossing".into(),
        x_label: "time (s)".into(),
        panels: vec![
            Panel::new("δ (mm)").with(Series::line("δ", sine(0.0))),
            Panel::new("θ1 (°)").with(Series::points("θ1", sine(0.5))),
            Panel::new("CDF").with(Series::cdf("|δ|", &[3.0, 1.0, 2.0, 5.0])),
        ],
        size: None,
    };
    check(stacked.into(), "stacked", &["θ1 (°)", "time (s)"]);

    let x: Vec<f64> = (0..31).map(|i| -30.0 + 2.0 * i as f64).collect();
    let y: Vec<f64> = (0..31).map(|j| -15.0 + j as f64).collect();
    let z = y
        .iter()
        .map(|&b| x.iter().map(|&a| (a / 30.0) * (b / 15.0)).collect())
        .collect();
    let surface = Surface {
        title: "ΔKp".into(),
        x_label: "e (mm)".into(),
        y_label: "ec (mm/s)".into(),
        z_label: "ΔKp".into(),
        x,
        y,
        z,
        overlay: vec![
            Series::line("trajectory", vec![(-20.0, -5.0), (0.0, 0.0), (10.0, 8.0)]),
            Series::points("onset", vec![(10.0, 8.0)]),
        ],
        size: None,
    };
    check(
        surface.into(),
        "surface",
        &["ec (mm/s)", "trajectory", "onset"],
    );

    let bars = BarChart {
        title: "Peak offset".into(),
        y_label: "peak |δ| (mm)".into(),
        categories: vec!["calm".into(), "tailwind".into(), "headwind".into()],
        groups: vec![
            BarGroup {
                name: "paper".into(),
                values: vec![49.31, 58.51, 39.92],
            },
            BarGroup {
                name: "antisway".into(),
                values: vec![50.0, 57.0, 41.0],
            },
        ],
        size: None,
    };
    check(bars.into(), "bars", &["tailwind", "antisway"]);

    let hist = Histogram {
        title: "Peak offsets".into(),
        x_label: "peak |δ| (mm)".into(),
        y_label: "fraction".into(),
        samples: vec![
            ("PID".into(), (0..100).map(|i| (i % 17) as f64).collect()),
            ("fuzzy".into(), (0..100).map(|i| (i % 11) as f64).collect()),
        ],
        bins: 12,
        normalize: true,
        size: None,
    };
    check(hist.into(), "hist", &["fraction", "fuzzy"]);
}

#[test]
fn bad_data_is_an_error_not_a_panic() {
    let s = Surface {
        title: "bad".into(),
        x: vec![0.0, 1.0],
        y: vec![0.0, 1.0],
        z: vec![vec![0.0]],
        ..Default::default()
    };
    let err = to_svg_string(&s.into()).unwrap_err();
    assert!(err.to_string().contains("one row per y"), "{err}");
    let b = BarChart {
        title: "b".into(),
        categories: vec!["a".into()],
        groups: vec![BarGroup {
            name: "g".into(),
            values: vec![],
        }],
        ..Default::default()
    };
    assert!(to_svg_string(&b.into()).is_err());
    // Empty or NaN-only series still draw (an empty axis), rather than failing.
    let l = LineChart::new("empty", "x", "y").with(Series::line("nan", vec![(f64::NAN, 1.0)]));
    assert!(to_svg_string(&l.into()).is_ok());
}

/// A log x axis labels its decades by value (a Bode plot's frequency axis).
#[test]
fn a_log_axis_labels_decades() {
    let pts: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let f = 10f64.powf(-2.0 + 4.0 * i as f64 / 100.0);
            (f, -20.0 * (1.0 + f * f).sqrt().log10())
        })
        .collect();
    let bode = Stacked {
        x_log: true,
        title: "Bode".into(),
        x_label: "frequency (Hz)".into(),
        panels: vec![Panel::new("gain (dB)").with(Series::line("L", pts))],
        size: None,
    };
    let svg = to_svg_string(&bode.into()).unwrap();
    for label in ["\n0.01\n", "\n0.1\n", "\n1\n", "\n10\n", "\n100\n"] {
        assert!(svg.contains(label), "no tick {label:?}");
    }
}
