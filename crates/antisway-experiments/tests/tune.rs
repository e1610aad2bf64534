use antisway_experiments::tune::{
    design_for_margins, ultimate_gain, MarginDesignOptions, UltimateGainOptions,
};

/// The ultimate-gain search is consistent with its own trials: below Ku the release
/// transient dies out, above it the oscillation persists, and its period is that of a
/// loop far faster than the 0.6 Hz swing (servo lag and sampling set it).
#[test]
fn ultimate_gain_brackets_a_sustained_oscillation() {
    let opts = UltimateGainOptions {
        iterations: 10,
        ..Default::default()
    };
    let r = ultimate_gain(&opts).unwrap();
    assert!(r.ku > opts.kp_range.0 && r.ku < opts.kp_range.1, "{}", r.ku);
    assert!(r.tu_s > 0.002 && r.tu_s < 0.5, "Tu {}", r.tu_s);
    // Every trial below the found Ku decayed below 1 µm; the paper's Kp is far below it.
    for t in &r.trials {
        if t.kp < 0.9 * r.ku {
            assert!(t.amplitude < 1e-6 || t.amplitude_ratio < 0.8, "{t:?}");
        }
    }
    assert!(r.ku > 0.3);
    assert!((r.kp - 0.6 * r.ku).abs() < 1e-12 && (r.kd - 0.075 * r.ku * r.tu_s).abs() < 1e-12);
}

#[test]
fn bad_bracket_is_reported() {
    let e = ultimate_gain(&UltimateGainOptions {
        kp_range: (1e-3, 2e-3),
        iterations: 2,
        ..Default::default()
    })
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("raise the bracket"), "{e}");
}

/// Nelder–Mead never returns worse than its start, and what it returns is a controller file
/// that parses back to the same gains.
#[test]
fn optimisation_improves_or_keeps_the_start_and_round_trips() {
    use antisway_experiments::cases::PAPER_CASES;
    use antisway_experiments::tune::{optimise, OptimiseOptions};
    let r = optimise(&OptimiseOptions {
        cases: vec![PAPER_CASES[1]],
        max_iters: 3,
        ..Default::default()
    })
    .unwrap();
    assert!(
        r.cost_mm <= r.start_cost_mm,
        "{} > {}",
        r.cost_mm,
        r.start_cost_mm
    );
    assert!(r.evaluations >= 4);
    let text = toml::to_string(&r.config).unwrap();
    let back: antisway_control::config::ControllerConfig = toml::from_str(&text).unwrap();
    assert_eq!((back.pid.kp, back.pid.ki, back.pid.kd), (r.kp, r.ki, r.kd));
}

/// Tuning that could change nothing is refused, naming what can be tuned: kinds without
/// PID gains (the result used to be the start, written as "none (tuned)"), and zero
/// iterations (which used to move Kp to the best initial-simplex vertex).
#[test]
fn optimisation_refuses_what_it_cannot_tune() {
    use antisway_control::config::{ControllerConfig, ControllerKind};
    use antisway_experiments::tune::{optimise, OptimiseOptions};
    for kind in [ControllerKind::None, ControllerKind::Adrc] {
        let e = optimise(&OptimiseOptions {
            start: ControllerConfig::of_kind(kind),
            max_iters: 1,
            ..Default::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("no PID gains"), "{e}");
        assert!(e.contains("pid, fuzzy-pid, feedforward-fuzzy-pid"), "{e}");
    }
    let e = optimise(&OptimiseOptions {
        max_iters: 0,
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("at least 1"), "{e}");
}

/// A start gain so large that the simplex's doubling takes it beyond the gains' bound: the
/// candidates that cannot be built are infinitely bad (argmin's Nelder–Mead panicked on
/// their error), and the search ends with a finite result. A margin design's start beyond
/// the bound is an error naming the gain.
#[test]
fn candidates_that_cannot_be_built_do_not_end_the_search() {
    use antisway_control::config::{ControllerConfig, ControllerKind};
    use antisway_experiments::cases::PAPER_CASES;
    use antisway_experiments::tune::{optimise, OptimiseOptions};
    let mut start = ControllerConfig::of_kind(ControllerKind::Pid);
    start.pid.kd = 1e12;
    let r = optimise(&OptimiseOptions {
        start: start.clone(),
        cases: vec![PAPER_CASES[1]],
        max_iters: 1,
        ..Default::default()
    })
    .unwrap();
    assert!(
        r.cost_mm.is_finite() && r.cost_mm <= r.start_cost_mm,
        "{r:?}"
    );
    // The margin design's start itself cannot be built: an error naming the gain.
    start.pid.kd = 0.0005;
    start.pid.kp = 1e308;
    let e = design_for_margins(&MarginDesignOptions {
        start,
        max_iters: 1,
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("`pid.kp`") && e.contains("±1e12"), "{e}");
}

/// `--scenario` takes built-in names only, and says so (a file path used to get "not a
/// built-in scenario" with no hint that files are not read).
#[test]
fn ultimate_gain_scenario_must_be_a_built_in_name() {
    let e = ultimate_gain(&UltimateGainOptions {
        scenario: "scenarios/paper-calm.toml".into(),
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("built-in scenario name only"), "{e}");
    assert!(e.contains("paper-calm, paper-tail"), "{e}");
}

/// The margin design speeds up the slowest closed-loop mode of the paper's PID while every
/// loop keeps its bounds, and the designed gains, simulated, cut the peak in the tailwind.
#[test]
fn the_margin_design_keeps_its_bounds_and_helps_in_simulation() {
    use antisway_experiments::cases::PAPER_CASES;
    use antisway_experiments::tune::{design_for_margins, MarginDesignOptions};
    let opts = MarginDesignOptions {
        max_iters: 60,
        cases: vec![PAPER_CASES[1]],
        ..Default::default()
    };
    let r = design_for_margins(&opts).unwrap();
    assert!(
        r.designed.decay_rate > 1.5 * r.start.decay_rate,
        "{:?} vs {:?}",
        r.designed,
        r.start
    );
    assert!(r.designed.delay_margin_s >= opts.min_delay_margin_s);
    assert!(r.designed.modulus_margin >= opts.min_modulus_margin);
    let (case, start, designed) = &r.peaks[0];
    assert_eq!(case, "paper-tail");
    assert!(designed < start, "{designed} ≥ {start} mm");
    let text = toml::to_string(&r.config).unwrap();
    let back: antisway_control::config::ControllerConfig = toml::from_str(&text).unwrap();
    assert_eq!((back.pid.kp, back.pid.ki, back.pid.kd), (r.kp, r.ki, r.kd));
}

/// What the margin design cannot do is refused by name: a fuzzy PID, bounds out of range, a
/// start that misses the bounds.
#[test]
fn the_margin_design_refuses_what_it_cannot_do() {
    use antisway_control::config::{ControllerConfig, ControllerKind};
    use antisway_experiments::tune::{design_for_margins, MarginDesignOptions};
    let err = |o: MarginDesignOptions| design_for_margins(&o).unwrap_err().to_string();
    let e = err(MarginDesignOptions {
        start: ControllerConfig::of_kind(ControllerKind::FuzzyPid),
        ..Default::default()
    });
    assert!(e.contains("fuzzy-pid") && e.contains("`pid`"), "{e}");
    let e = err(MarginDesignOptions {
        min_modulus_margin: 1.5,
        ..Default::default()
    });
    assert!(e.contains("modulus margin"), "{e}");
    let e = err(MarginDesignOptions {
        min_delay_margin_s: f64::NAN,
        ..Default::default()
    });
    assert!(e.contains("delay margin"), "{e}");
    // The paper's PID keeps 24.4 ms with the wheel held: 30 ms is more than it has.
    let e = err(MarginDesignOptions {
        min_delay_margin_s: 0.030,
        ..Default::default()
    });
    assert!(e.contains("misses a bound") && e.contains("24.4 ms"), "{e}");
}
