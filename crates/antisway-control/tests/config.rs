use antisway_control::config::*;
use antisway_control::*;

const LIMITS: JointLimits = JointLimits {
    max_speed: 0.5,
    min_angle: -0.5,
    max_angle: 0.5,
};

#[test]
fn minimal_file_gives_the_papers_controller() {
    let c: ControllerConfig = toml::from_str("kind = \"fuzzy-pid\"").unwrap();
    assert_eq!(c.kind, ControllerKind::FuzzyPid);
    assert_eq!((c.pid.kp, c.pid.ki, c.pid.kd), (0.3, 0.072, 0.0005));
    assert_eq!(c.fuzzy.error_range, [-30.0, 30.0]);
    assert_eq!(c.fuzzy.error_rate_range, [-15.0, 15.0]);
    assert_eq!(c.fuzzy.rules, "paper");
}

#[test]
fn round_trip_through_toml() {
    for kind in ControllerKind::ALL {
        let mut c = ControllerConfig::of_kind(kind);
        c.pid.kp = 0.123;
        c.adrc.input_gain = Some(-0.7);
        let text = toml::to_string(&c).unwrap();
        let back: ControllerConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c, "{text}");
        assert_eq!(ControllerKind::from_name(kind.name()), Some(kind));
    }
}

#[test]
fn unknown_fields_and_kinds_are_errors_naming_them() {
    let e = toml::from_str::<ControllerConfig>("kind = \"pid\"\n[pid]\nkpp = 1.0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("kpp"), "{e}");
    let e = toml::from_str::<ControllerConfig>("kind = \"lqr-magic\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("lqr-magic"), "{e}");
}

#[test]
fn factory_reports_what_is_missing_or_wrong() {
    let fz = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
    assert!(matches!(
        build(&fz, LIMITS, 1e-3, BuildParts::default()),
        Err(ConfigError::MissingSchedule("fuzzy-pid"))
    ));
    let ff = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
    let parts = BuildParts {
        schedule: Some(Box::new(ZeroSchedule)),
        ..Default::default()
    };
    assert!(matches!(
        build(&ff, LIMITS, 1e-3, parts),
        Err(ConfigError::MissingBalance(_))
    ));
    let adrc = ControllerConfig::of_kind(ControllerKind::Adrc);
    assert!(matches!(
        build(&adrc, LIMITS, 1e-3, BuildParts::default()),
        Err(ConfigError::MissingInputGain)
    ));
    let mut bad = ControllerConfig::of_kind(ControllerKind::Pid);
    bad.pid.direction = 0.5;
    let e = build(&bad, LIMITS, 1e-3, BuildParts::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("direction"), "{e}");
    bad.pid.direction = 1.0;
    bad.pid.tracking_time = 1e-4;
    let e = build(&bad, LIMITS, 1e-3, BuildParts::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("tracking_time"), "{e}");
    let mut lim = LIMITS;
    lim.max_speed = f64::NAN;
    let ok = ControllerConfig::of_kind(ControllerKind::Pid);
    assert!(matches!(
        build(&ok, lim, 1e-3, BuildParts::default()),
        Err(ConfigError::Limits)
    ));
    for kind in [ControllerKind::None, ControllerKind::Pid] {
        assert!(build(
            &ControllerConfig::of_kind(kind),
            LIMITS,
            1e-3,
            BuildParts::default()
        )
        .is_ok());
    }
}

/// Every shipped controller file parses and builds for the paper robot.
#[test]
fn shipped_controller_files_parse_and_build() {
    let n = build_every_controller_file_in("controllers");
    assert!(n >= 5, "{n} files");
}

/// Parses and builds (for the paper robot at 1 kHz) every .toml file in the repository's
/// directory `dir`; how many there were.
fn build_every_controller_file_in(dir: &str) -> usize {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(dir);
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let c: ControllerConfig =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        build_for_robot(&c, LIMITS, 1e-3, &antisway_model::Robot::paper(), 0.0, None)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    n
}

/// `--controller feedforward-fuzzy-pid` (of_kind) is the shipped file.
#[test]
fn feedforward_defaults_equal_the_shipped_file() {
    let text = include_str!("../../../controllers/feedforward_fuzzy_pid.toml");
    let mut file: ControllerConfig = toml::from_str(text).unwrap();
    file.label = None;
    let mut dflt = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
    dflt.fuzzy.nonnegative_gains = Some(true);
    assert_eq!(file, dflt);
}

/// `ControllerKind::sections` lists what the law reads: doubling the PID gains changes the
/// commands of exactly the kinds that claim `pid`, and the ADRC bandwidth only ADRC's; the
/// other kinds refuse the change (it would change nothing).
#[test]
fn kinds_read_exactly_the_sections_they_list() {
    let robot = antisway_model::Robot::paper();
    let commands = |c: &ControllerConfig| -> Result<Vec<f64>, BuildError> {
        let mut ctl = build_for_robot(c, LIMITS, 1e-3, &robot, 0.0, None)?;
        Ok((0..200)
            .map(|i| {
                let t = i as f64 * 1e-3;
                ctl.step(&Measurement {
                    time: t,
                    dt: 1e-3,
                    body_offset: 2e-3 * (1.0 + t),
                    body_offset_rate: 2e-3,
                    forearm_pitch: 0.0,
                    rear_pitch: Some((0.01 * t, 0.01)),
                })
                .forearm_speed
            })
            .collect())
    };
    let unused = |r: Result<Vec<f64>, BuildError>| {
        matches!(
            r,
            Err(BuildError::Config(ConfigError::UnusedSection { .. }))
        )
    };
    for kind in ControllerKind::ALL {
        let base = ControllerConfig::of_kind(kind);
        let mut pid = base.clone();
        pid.pid.kp *= 2.0;
        pid.pid.ki *= 2.0;
        pid.pid.kd *= 2.0;
        let mut adrc = base.clone();
        adrc.adrc.controller_bandwidth *= 2.0;
        let b = commands(&base).unwrap();
        if kind.uses_pid_gains() {
            assert_ne!(commands(&pid).unwrap(), b, "{kind:?} pid");
        } else {
            assert!(unused(commands(&pid)), "{kind:?} pid");
        }
        if kind.sections().contains(&"adrc") {
            assert_ne!(commands(&adrc).unwrap(), b, "{kind:?} adrc");
        } else {
            assert!(unused(commands(&adrc)), "{kind:?} adrc");
        }
    }
}

/// Commands (and the scheduled Kp, Ki, Kd) of `c` over a sweep of offsets and rates that
/// crosses the table's cells.
fn steps_over_cells(c: &mut dyn Controller) -> Vec<(f64, [f64; 3])> {
    (0..3000)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let speed = c
                .step(&Measurement {
                    time: t,
                    dt: 1e-3,
                    body_offset: 0.02 * (3.1 * t).sin(),
                    body_offset_rate: 0.01 * (1.7 * t).cos(),
                    forearm_pitch: 0.0,
                    rear_pitch: Some((0.01 * t, 0.01)),
                })
                .forearm_speed;
            let g = c.gains_in_use().unwrap();
            (speed, [g.kp, g.ki, g.kd])
        })
        .collect()
}

/// `fuzzy.table_grid` makes the controller step on the table a sweep would build for the
/// same grid, bit for bit — not on the exact engine, from which its gains differ by no more
/// than the table's own error report — for both fuzzy kinds.
#[test]
fn a_table_grid_steps_on_the_tabulated_schedule() {
    let robot = antisway_model::Robot::paper();
    for kind in [
        ControllerKind::FuzzyPid,
        ControllerKind::FeedforwardFuzzyPid,
    ] {
        let exact_cfg = ControllerConfig::of_kind(kind);
        let mut cfg = exact_cfg.clone();
        cfg.fuzzy.table_grid = Some(41);
        let build_own =
            |c: &ControllerConfig| build_for_robot(c, LIMITS, 1e-3, &robot, 0.0, None).unwrap();
        let tabulated = steps_over_cells(build_own(&cfg).as_mut());
        let (table, mut engine) = SharedTables::gain_table(&cfg, None, 41).unwrap().unwrap();
        let error = table.max_error(&mut engine);
        let mut parts = BuildParts {
            schedule: Some(Box::new(TableSchedule(std::sync::Arc::new(table)))),
            input_gain: kinematic_input_gain(&robot),
            ..BuildParts::default()
        };
        if kind == ControllerKind::FeedforwardFuzzyPid {
            parts.balance = Some(Box::new(ModelBalance::new(robot.clone(), 0.0)));
        }
        let reference = steps_over_cells(build(&exact_cfg, LIMITS, 1e-3, parts).unwrap().as_mut());
        assert_eq!(tabulated, reference, "{kind:?}");
        let exact = steps_over_cells(build_own(&exact_cfg).as_mut());
        assert_ne!(tabulated, exact, "{kind:?}");
        let bound = [error.kp, error.ki, error.kd];
        for ((_, a), (_, b)) in tabulated.iter().zip(&exact) {
            for i in 0..3 {
                assert!(
                    (a[i] - b[i]).abs() <= 2.0 * bound[i],
                    "{kind:?}: {a:?} {b:?} {bound:?}"
                );
            }
        }
    }
}

#[test]
fn a_bad_table_grid_is_refused_by_name() {
    assert!(TABLE_GRID_RANGE.contains(&MAX_GAIN_TABLE_POINTS.to_string()));
    let robot = antisway_model::Robot::paper();
    for grid in [0, 1, MAX_GAIN_TABLE_POINTS + 1] {
        let mut cfg = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
        cfg.fuzzy.table_grid = Some(grid);
        let err = build_for_robot(&cfg, LIMITS, 1e-3, &robot, 0.0, None)
            .err()
            .unwrap_or_else(|| panic!("grid {grid} was accepted"))
            .to_string();
        assert!(err.contains("fuzzy.table_grid"), "{grid}: {err}");
    }
    // Where there is no schedule the key is read by nothing: refused as such (it was ignored).
    let mut pid = ControllerConfig::of_kind(ControllerKind::Pid);
    pid.fuzzy.table_grid = Some(41);
    let err = build_for_robot(&pid, LIMITS, 1e-3, &robot, 0.0, None)
        .err()
        .expect("a table grid under kind = \"pid\" was accepted")
        .to_string();
    assert!(
        err.contains("`fuzzy.table_grid`") && err.contains("does not read it"),
        "{err}"
    );
}

/// `feedforward.table_points` makes the feedforward read its inverse statics from a
/// `BalanceTable` of that many points over the robot's rear-pitch range, bit for bit.
#[test]
fn table_points_step_on_the_tabulated_inverse_statics() {
    let robot = antisway_model::Robot::paper();
    let exact_cfg = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
    let mut cfg = exact_cfg.clone();
    cfg.feedforward.table_points = Some(257);
    let tabulated = steps_over_cells(
        build_for_robot(&cfg, LIMITS, 1e-3, &robot, 0.0, None)
            .unwrap()
            .as_mut(),
    );
    let table = BalanceTable::for_robot(&robot, 0.0, 257).unwrap();
    let parts = BuildParts {
        schedule: Some(Box::new(EngineSchedule::builtin("paper").unwrap())),
        balance: Some(Box::new(TabulatedBalance(std::sync::Arc::new(table)))),
        input_gain: kinematic_input_gain(&robot),
    };
    let reference = steps_over_cells(build(&exact_cfg, LIMITS, 1e-3, parts).unwrap().as_mut());
    assert_eq!(tabulated, reference);
    let exact = steps_over_cells(
        build_for_robot(&exact_cfg, LIMITS, 1e-3, &robot, 0.0, None)
            .unwrap()
            .as_mut(),
    );
    assert_ne!(tabulated, exact);
}

#[test]
fn bad_table_points_are_refused_by_name() {
    assert!(TABLE_POINTS_RANGE.contains(&BALANCE_TABLE_POINTS.0.to_string()));
    assert!(TABLE_POINTS_RANGE.contains(&BALANCE_TABLE_POINTS.1.to_string()));
    let robot = antisway_model::Robot::paper();
    for points in [0, 1, BALANCE_TABLE_POINTS.1 + 1] {
        let mut cfg = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
        cfg.feedforward.table_points = Some(points);
        let err = build_for_robot(&cfg, LIMITS, 1e-3, &robot, 0.0, None)
            .err()
            .unwrap_or_else(|| panic!("{points} points were accepted"))
            .to_string();
        assert!(err.contains("feedforward.table_points"), "{points}: {err}");
    }
}

// ---- A .fis/.fll schedule is matched by names and its ranges must be the controller's ----

use antisway_fuzzy::{Antecedent, Engine};

fn paper_engine() -> Engine {
    EngineSchedule::builtin("paper").unwrap().engine().clone()
}

fn remap_inputs(a: &mut Antecedent, map: &[usize]) {
    match a {
        Antecedent::Is { input, .. } => *input = map[*input],
        Antecedent::And(x, y) | Antecedent::Or(x, y) => {
            remap_inputs(x, map);
            remap_inputs(y, map);
        }
    }
}

/// The paper's system with its inputs stored as (ec, e) and its outputs as (dKd, dKp, dKi):
/// the same system, in another order.
fn reordered() -> Engine {
    let mut spec = paper_engine().into_spec();
    spec.inputs.swap(0, 1);
    let outs = [2usize, 0, 1]; // new position of old output k
    let old = spec.outputs.clone();
    for (k, v) in old.into_iter().enumerate() {
        spec.outputs[outs[k]] = v;
    }
    for r in &mut spec.rule_blocks[0].rules {
        remap_inputs(&mut r.antecedent, &[1, 0]);
        for c in &mut r.consequents {
            c.output = outs[c.output];
        }
    }
    Engine::new(spec).unwrap()
}

#[test]
fn schedule_inputs_and_outputs_are_matched_by_name() {
    let mut paper = EngineSchedule::builtin("paper").unwrap();
    let mut swapped = EngineSchedule::new(reordered()).unwrap();
    for (e, ec) in [(12.0, -3.0), (-25.0, 7.5), (4.0, 14.0)] {
        let (a, b) = (paper.corrections(e, ec), swapped.corrections(e, ec));
        assert_eq!((a.kp, a.ki, a.kd), (b.kp, b.ki, b.kd), "at ({e}, {ec})");
        assert!(
            a.kp != a.kd && a.ki != 0.0,
            "the point tells the outputs apart"
        );
    }
}

#[test]
fn a_schedule_with_other_names_is_refused_naming_the_expected_ones() {
    let mut spec = paper_engine().into_spec();
    spec.inputs[1].name = "rate".into();
    let err = EngineSchedule::new(Engine::new(spec).unwrap()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the gain schedule's inputs must be named `e` and `ec` (in any order); the system's are named `e`, `rate`"
    );
    let mut spec = paper_engine().into_spec();
    spec.outputs[0].name = "Kp".into();
    let err = EngineSchedule::new(Engine::new(spec).unwrap()).unwrap_err();
    assert!(err.to_string().contains("`dKp`, `dKi` and `dKd`"), "{err}");
}

#[test]
fn a_schedule_whose_ranges_differ_from_the_controllers_domains_is_refused() {
    let mut spec = paper_engine().into_spec();
    spec.inputs[0].minimum = -0.01;
    spec.inputs[0].maximum = 0.01;
    let narrow = Engine::new(spec).unwrap();
    let config: ControllerConfig = toml::from_str("kind = \"fuzzy-pid\"").unwrap();
    let err = schedule_for(&config, Some(narrow.clone())).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("input `e` of the fuzzy system has range [-0.01, 0.01]")
            && msg.contains("`fuzzy.error_range` is [-30, 30]")
            && msg.contains("fuzzy.error_gain"),
        "{msg}"
    );
    // The same refusal where controllers are built.
    assert!(build_for_robot(
        &config,
        LIMITS,
        0.001,
        &antisway_model::Robot::paper(),
        0.0,
        Some(narrow)
    )
    .is_err());
    // A domain the built-in rules do not cover is refused too; equal ones are accepted.
    let wide: ControllerConfig =
        toml::from_str("kind = \"fuzzy-pid\"\n[fuzzy]\nerror_rate_range = [-60.0, 60.0]").unwrap();
    let msg = schedule_for(&wide, None).unwrap_err().to_string();
    assert!(
        msg.contains("`ec`") && msg.contains("fuzzy.error_rate_range"),
        "{msg}"
    );
    assert!(schedule_for(&config, None).is_ok());
    assert!(schedule_for(&config, Some(reordered())).is_ok());
}

/// A value written in a section the kind does not read would change nothing: it is refused,
/// naming its key, the kind and the kinds that read the section (it was checked, then dropped
/// without a word). ADRC reads `pid.target_offset` alone of `[pid]`. Every section at its
/// defaults, as written configs carry them, passes.
#[test]
fn values_in_sections_the_kind_does_not_read_are_refused() {
    let robot = antisway_model::Robot::paper();
    let build_text = |text: &str| {
        let c: ControllerConfig = toml::from_str(text).unwrap();
        build_for_robot(&c, LIMITS, 1e-3, &robot, 0.0, None)
            .err()
            .map(|e| e.to_string())
    };
    let adrc = include_str!("../../../controllers/adrc.toml");
    let paper_pid = include_str!("../../../controllers/paper_pid.toml");
    for (text, key, kind, readers) in [
        (
            format!("{adrc}\n[pid]\nkp = 99.0\n"),
            "pid.kp",
            "adrc",
            "`pid`, `fuzzy-pid` and `feedforward-fuzzy-pid` (`adrc` reads only `pid.target_offset`)",
        ),
        (
            format!("{paper_pid}\n[fuzzy]\nerror_gain = 2.0\n"),
            "fuzzy.error_gain",
            "pid",
            "`fuzzy-pid` and `feedforward-fuzzy-pid`",
        ),
        (
            format!("{paper_pid}\n[fuzzy]\nrules = \"paper-classic-kd\"\n"),
            "fuzzy.rules",
            "pid",
            "`fuzzy-pid` and `feedforward-fuzzy-pid`",
        ),
        (
            format!("{paper_pid}\n[adrc]\nobserver_bandwidth = 900.0\n"),
            "adrc.observer_bandwidth",
            "pid",
            "`adrc`",
        ),
        (
            "kind = \"fuzzy-pid\"\n[feedforward]\ngain = 0.5".into(),
            "feedforward.gain",
            "fuzzy-pid",
            "`feedforward-fuzzy-pid`",
        ),
        (
            "kind = \"none\"\n[pid]\ndirection = 2.0".into(),
            "pid.direction",
            "none",
            "`pid`, `fuzzy-pid` and `feedforward-fuzzy-pid`",
        ),
        (
            "kind = \"pid\"\n[feedforward]\nobserver_bandwidth = -1.0".into(),
            "feedforward.observer_bandwidth",
            "pid",
            "`feedforward-fuzzy-pid`",
        ),
        (
            "kind = \"none\"\n[pid]\ntarget_offset = 0.01".into(),
            "pid.target_offset",
            "none",
            "`pid`",
        ),
    ] {
        let e = build_text(&text).unwrap_or_else(|| panic!("{text} built"));
        assert!(
            e.starts_with(&format!("`{key}`: controller kind `{kind}` does not read it"))
                && e.contains(readers)
                && e.contains("remove it"),
            "{text}: {e}"
        );
    }
    // ADRC reads pid.target_offset.
    assert_eq!(
        build_text(&format!("{adrc}\n[pid]\ntarget_offset = 0.001\n")),
        None
    );
    // Every section at its defaults, for every kind.
    for kind in ControllerKind::ALL {
        let text = toml::to_string(&ControllerConfig::of_kind(kind)).unwrap();
        assert_eq!(build_text(&text), None, "{text}");
    }
}

/// The error's list of the kinds that read a section agrees with `ControllerKind::sections`.
#[test]
fn the_kinds_named_as_reading_a_section_are_those_that_do() {
    let robot = antisway_model::Robot::paper();
    let changed = |section: &str| -> ControllerConfig {
        let mut c = ControllerConfig::of_kind(ControllerKind::None);
        match section {
            "pid" => c.pid.kp = 1.0,
            "fuzzy" => c.fuzzy.error_gain = 2.0,
            "feedforward" => c.feedforward.gain = 0.5,
            _ => c.adrc.controller_bandwidth = 20.0,
        }
        c
    };
    for section in ["pid", "fuzzy", "feedforward", "adrc"] {
        let Err(BuildError::Config(ConfigError::UnusedSection { readers, .. })) =
            build_for_robot(&changed(section), LIMITS, 1e-3, &robot, 0.0, None)
        else {
            panic!("{section}: not refused");
        };
        for kind in ControllerKind::ALL {
            let named = readers.contains(&format!("`{}`", kind.name()));
            let partly = readers.contains(&format!("`{}` reads only", kind.name()));
            assert_eq!(
                named && !partly,
                kind.sections().contains(&section),
                "{section}: {kind:?} in {readers}"
            );
        }
    }
}

/// The tuned controllers, written with every section, still load and build.
#[test]
fn written_configs_with_every_section_build() {
    let n = build_every_controller_file_in("sweeps/tuned");
    assert!(n >= 3, "{n} files");
}

/// Builds the controller of `text` for the paper robot at 1 kHz; the error's message if any.
fn build_error(text: &str) -> Option<String> {
    let c: ControllerConfig = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    build_for_robot(&c, LIMITS, 1e-3, &antisway_model::Robot::paper(), 0.0, None)
        .err()
        .map(|e| e.to_string())
}

/// A sample period outside 1e-9 … 1000 s is refused when the controller is built (5e-324 s
/// was taken, and its rate filter's 1/dt overflowed at the first sample); the ends build.
#[test]
fn sample_periods_outside_their_range_are_refused() {
    // (`none`: a PID's own checks tie its tracking time to the period.)
    let c = ControllerConfig::of_kind(antisway_control::config::ControllerKind::None);
    let robot = antisway_model::Robot::paper();
    let (lo, hi) = antisway_control::SAMPLE_PERIOD_RANGE;
    for (dt, ok) in [
        (lo, true),
        (hi, true),
        (5e-324, false),
        (0.0, false),
        (1e300, false),
        (f64::NAN, false),
    ] {
        let r = build_for_robot(&c, LIMITS, dt, &robot, 0.0, None);
        assert_eq!(r.is_ok(), ok, "{dt:e}");
        if let Err(e) = r {
            assert!(e.to_string().contains("1e-9 to 1000 s"), "{e}");
        }
    }
}

/// The bounds on gains, multipliers and the target refuse nothing a controller would use:
/// each at its limit (or just inside the paper robot's reach) builds.
#[test]
fn values_at_their_bounds_build() {
    for text in [
        "kind = \"pid\"\n[pid]\nkp = 1e12\nki = -1e12\nkd = 1e12\n",
        "kind = \"pid\"\n[pid]\ntarget_offset = -0.77\n",
        "kind = \"adrc\"\n[pid]\ntarget_offset = 0.77\n",
        "kind = \"fuzzy-pid\"\n[fuzzy]\ncorrection_gains = [1e6, -1e6, 0.0]\n",
        "kind = \"feedforward-fuzzy-pid\"\n[feedforward]\ngain = 1e6\n",
    ] {
        assert_eq!(build_error(text), None, "{text}");
    }
}

/// Every refused value is named by its key as the file writes it, `section.key` (a NaN
/// `feedforward.gain` was "`feedforward`: feedforward_gain must be finite", an internal name).
#[test]
fn every_refusal_names_the_key_as_written_in_the_file() {
    let cases: &[(&str, &str, &str)] = &[
        ("pid", "kp", "nan"),
        ("pid", "ki", "inf"),
        ("pid", "kd", "nan"),
        ("pid", "target_offset", "nan"),
        ("pid", "offset_scale", "0.0"),
        ("pid", "speed_scale", "-1.0"),
        ("pid", "direction", "0.5"),
        ("pid", "derivative_filter_time", "-1.0"),
        ("pid", "tracking_time", "0.0"),
        ("fuzzy", "error_gain", "nan"),
        ("fuzzy", "error_rate_gain", "0.0"),
        ("fuzzy", "error_range", "[30.0, -30.0]"),
        ("fuzzy", "error_rate_range", "[1.0, nan]"),
        ("fuzzy", "correction_gains", "[1.0, inf, 1.0]"),
        ("feedforward", "gain", "nan"),
        ("feedforward", "observer_bandwidth", "-1.0"),
        ("feedforward", "input_gain", "0.0"),
        // Finite, but beyond what the law's products hold (they overflowed at run time)
        // or what δ = l8·sin β reaches.
        ("pid", "kp", "1e13"),
        ("pid", "ki", "-1e13"),
        ("pid", "kd", "1e308"),
        ("pid", "target_offset", "1e300"),
        ("pid", "target_offset", "-0.8"),
        ("fuzzy", "correction_gains", "[1.0, 1.0, 2e6]"),
        ("feedforward", "gain", "-2e6"),
    ];
    for &(section, key, value) in cases {
        let kind = match section {
            "feedforward" => "feedforward-fuzzy-pid",
            _ => "fuzzy-pid",
        };
        let text = format!("kind = \"{kind}\"\n[{section}]\n{key} = {value}\n");
        let e = build_error(&text).unwrap_or_else(|| panic!("{text}: built"));
        assert!(
            e.starts_with(&format!("`{section}.{key}`: ")),
            "{text}: {e}"
        );
    }
    for (text, key) in [
        ("[adrc]\ninput_gain = nan", "adrc.input_gain"),
        (
            "[adrc]\ncontroller_bandwidth = 0.0",
            "adrc.controller_bandwidth",
        ),
        (
            "[adrc]\nobserver_bandwidth = -3.0",
            "adrc.observer_bandwidth",
        ),
        (
            "[adrc]\nobserver_bandwidth = 900.0",
            "adrc.observer_bandwidth",
        ),
        ("[pid]\ntarget_offset = inf", "pid.target_offset"),
        ("[pid]\ntarget_offset = 0.9", "pid.target_offset"),
    ] {
        let text = format!("kind = \"adrc\"\n{text}\n");
        let e = build_error(&text).unwrap_or_else(|| panic!("{text}: built"));
        assert!(e.starts_with(&format!("`{key}`: ")), "{text}: {e}");
    }
    // A tabulated schedule's ranges are checked before it is tabulated, by name.
    let e = build_error(
        "kind = \"fuzzy-pid\"\n[fuzzy]\ntable_grid = 41\nerror_rate_range = [15.0, -15.0]\n",
    )
    .unwrap();
    assert!(e.starts_with("`fuzzy.error_rate_range`: "), "{e}");
    let c: ControllerConfig =
        toml::from_str("kind = \"fuzzy-pid\"\n[fuzzy]\nerror_range = [1.0, 1.0]\n").unwrap();
    let e = SharedTables::gain_table(&c, None, 41)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("`fuzzy.error_range`: "), "{e}");
}

/// Scales, bandwidths and b0 that would switch the law off (an underflowing product: control
/// off, no fault, no message) or overflow it are refused with the key, the range and why;
/// every value a user would set is accepted. The ranges are the constants the docs quote.
#[test]
fn scales_bandwidths_and_input_gains_out_of_range_are_refused() {
    assert_eq!(SCALE_RANGE, (1e-12, 1e12));
    assert_eq!(BANDWIDTH_MIN, 1e-3);
    assert_eq!(INPUT_GAIN_RANGE, (1e-6, 1e6));
    let refused = [
        ("pid", "offset_scale", "1e-320", "1e-12 to 1e12"),
        ("pid", "offset_scale", "1e-13", "1e-12 to 1e12"),
        ("pid", "offset_scale", "1e300", "1e-12 to 1e12"),
        ("pid", "speed_scale", "1e-320", "1e-12 to 1e12"),
        ("pid", "speed_scale", "1e13", "1e-12 to 1e12"),
        ("fuzzy", "error_gain", "1e-320", "1e-12 to 1e12"),
        ("fuzzy", "error_rate_gain", "1e308", "1e-12 to 1e12"),
        ("feedforward", "observer_bandwidth", "1e-320", "0.001 rad/s"),
        ("feedforward", "input_gain", "1e308", "1e-6 to 1e6 m/rad"),
        ("feedforward", "input_gain", "-1e-7", "1e-6 to 1e6 m/rad"),
        ("adrc", "observer_bandwidth", "1e-320", "0.001 rad/s"),
        ("adrc", "controller_bandwidth", "1e-320", "0.001 rad/s"),
        ("adrc", "input_gain", "1e308", "1e-6 to 1e6 m/rad"),
        ("adrc", "input_gain", "-1e308", "1e-6 to 1e6 m/rad"),
        ("adrc", "input_gain", "1e-320", "1e-6 to 1e6 m/rad"),
    ];
    let kind_of = |section: &str| match section {
        "feedforward" => "feedforward-fuzzy-pid",
        "adrc" => "adrc",
        _ => "fuzzy-pid",
    };
    for (section, key, value, range) in refused {
        let text = format!(
            "kind = \"{}\"\n[{section}]\n{key} = {value}\n",
            kind_of(section)
        );
        let e = build_error(&text).unwrap_or_else(|| panic!("{text}: built"));
        assert!(
            e.starts_with(&format!("`{section}.{key}`: ")) && e.contains(range),
            "{text}: {e}"
        );
    }
    let accepted = [
        ("pid", "offset_scale", "1.0"),
        ("pid", "offset_scale", "1e9"),
        ("pid", "offset_scale", "39.37007874015748"),
        ("pid", "speed_scale", "0.017453292519943295"),
        ("pid", "speed_scale", "0.10471975511965977"),
        ("pid", "speed_scale", "1e-6"),
        ("fuzzy", "error_gain", "0.001"),
        ("fuzzy", "error_rate_gain", "1000.0"),
        ("feedforward", "observer_bandwidth", "0.0"),
        ("feedforward", "observer_bandwidth", "0.5"),
        ("feedforward", "input_gain", "-0.356"),
        ("adrc", "observer_bandwidth", "1.0"),
        ("adrc", "controller_bandwidth", "0.01"),
        ("adrc", "input_gain", "-0.17"),
        ("adrc", "input_gain", "-0.001"),
        ("adrc", "input_gain", "12.0"),
    ];
    for (section, key, value) in accepted {
        let text = format!(
            "kind = \"{}\"\n[{section}]\n{key} = {value}\n",
            kind_of(section)
        );
        assert_eq!(build_error(&text), None, "{text}");
    }
}

/// `fuzzy.rules` beside `fuzzy.file` is refused whatever its value, naming both keys
/// (`rules = "paper"` was dropped without a word); a config with a file is written without
/// `rules` and reads back the same.
#[test]
fn rules_beside_a_file_are_refused_whatever_their_value() {
    for rules in ["paper", "paper-classic-kd", "mine"] {
        let text =
            format!("kind = \"fuzzy-pid\"\n[fuzzy]\nrules = \"{rules}\"\nfile = \"x.fis\"\n");
        let e = toml::from_str::<ControllerConfig>(&text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`fuzzy.rules` and `fuzzy.file` are both given") && e.contains("remove one"),
            "{text}: {e}"
        );
    }
    let mut c = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
    c.fuzzy.file = Some("rules.fis".into());
    let text = toml::to_string(&c).unwrap();
    assert!(!text.contains("rules ="), "{text}");
    assert_eq!(toml::from_str::<ControllerConfig>(&text).unwrap(), c);
    // Either alone reads as before.
    let c: ControllerConfig =
        toml::from_str("kind = \"fuzzy-pid\"\n[fuzzy]\nfile = \"x.fis\"\n").unwrap();
    assert_eq!(
        (c.fuzzy.rules.as_str(), c.fuzzy.file.as_deref()),
        ("paper", Some("x.fis"))
    );
    let c: ControllerConfig =
        toml::from_str("kind = \"fuzzy-pid\"\n[fuzzy]\nrules = \"paper-classic-kd\"\n").unwrap();
    assert_eq!(c.fuzzy.rules, "paper-classic-kd");
}

/// `fuzzy.file` must name a .fis or .fll file: an empty name read the controller file's
/// directory ("Is a directory (os error 21)", no key named).
#[test]
fn a_fuzzy_file_that_names_no_rule_base_is_refused_by_key() {
    let read = |file: &str| {
        toml::from_str::<ControllerConfig>(&format!(
            "kind = \"fuzzy-pid\"\n[fuzzy]\nfile = {file:?}\n"
        ))
        .map(|_| ())
        .map_err(|e| e.to_string())
    };
    for empty in ["", "  "] {
        let e = read(empty).unwrap_err();
        assert!(
            e.contains("`fuzzy.file` is empty")
                && e.contains("give the .fis or .fll file's name, relative to the controller file"),
            "{empty:?}: {e}"
        );
    }
    for bad in ["rules", "rules.toml", "dir/", "dir.fis/", ".fis", "a.fis\\"] {
        let e = read(bad).unwrap_err();
        assert!(
            e.contains(&format!(
                "`fuzzy.file` = {bad:?} does not name a .fis or .fll file"
            )) && e.contains("relative to the controller file"),
            "{bad:?}: {e}"
        );
    }
    for good in [
        "x.fis",
        "X.FLL",
        "sub/dir.v2/rules.fll",
        "..\\up\\r.Fis",
        "/abs/r.fis",
    ] {
        assert_eq!(read(good), Ok(()), "{good:?}");
    }
}
