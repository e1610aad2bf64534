use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::{NoRuleFired, OutOfRange, Sampling};

fn grid() -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for i in 0..=6 {
        for j in 0..=6 {
            v.push((
                -30.0 + 10.0 * i as f64 + 0.37,
                -15.0 + 5.0 * j as f64 - 0.11,
            ));
        }
    }
    v
}

/// The closed-form centroid agrees with a 100 000-interval trapezoidal integration.
#[test]
fn exact_centroid_matches_fine_integration() {
    for dkd in [DkdTable::AsPrinted, DkdTable::Classic] {
        let exact = fuzzy_pid(dkd);
        let fine = exact.with_sampling(Sampling::Trapezoidal(20_001)).unwrap();
        let mut worst = 0.0f64;
        for (e, ec) in grid() {
            let (a, _) = exact
                .eval(&[e.clamp(-30.0, 30.0), ec.clamp(-15.0, 15.0)])
                .unwrap();
            let (b, _) = fine
                .eval(&[e.clamp(-30.0, 30.0), ec.clamp(-15.0, 15.0)])
                .unwrap();
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).abs());
            }
        }
        assert!(worst < 1e-7, "worst {worst}");
    }
}

/// At the origin only ZO (μ = 1) and its neighbours (μ = 1/16 at one step) matter; the
/// printed ΔKd table is Table 2, so ΔKd/ΔKp = 0.06/0.6 = 0.1 exactly in shape.
#[test]
fn printed_dkd_is_scaled_dkp() {
    let e = fuzzy_pid(DkdTable::AsPrinted);
    for (x, y) in grid() {
        let (out, _) = e
            .eval(&[x.clamp(-30.0, 30.0), y.clamp(-15.0, 15.0)])
            .unwrap();
        assert!((out[2] - 0.1 * out[0]).abs() < 1e-12, "{out:?}");
    }
    let c = fuzzy_pid(DkdTable::Classic);
    let (a, _) = c.eval(&[0.0, 0.0]).unwrap();
    let (b, _) = e.eval(&[0.0, 0.0]).unwrap();
    assert!((a[2] - b[2]).abs() > 1e-4);
}

/// A dense grid against a fine straight-line integration: catches envelope-walk slips that
/// only show where two clipped sets cross near a segment end.
#[test]
fn exact_centroid_on_a_dense_grid() {
    let exact = fuzzy_pid(DkdTable::Classic);
    let fine = exact.with_sampling(Sampling::Trapezoidal(10_001)).unwrap();
    let widths = [1.2, 0.36, 0.12];
    let mut worst = 0.0f64;
    for i in 0..=30 {
        for j in 0..=30 {
            let x = [-30.0 + 2.0 * i as f64, -15.0 + j as f64];
            let (a, _) = exact.eval(&x).unwrap();
            let (b, _) = fine.eval(&x).unwrap();
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).abs() / widths[k]);
            }
        }
    }
    assert!(worst < 1e-7, "worst relative difference {worst}");
}

#[test]
fn out_of_range_is_clamped_and_reported() {
    let e = fuzzy_pid(DkdTable::AsPrinted);
    let (a, st) = e.eval(&[45.0, 0.0]).unwrap();
    assert_eq!(st.inputs_out_of_range, 0b01);
    let (b, _) = e.eval(&[30.0, 0.0]).unwrap();
    assert_eq!(a, b);
    let ev = e.with_policies(OutOfRange::Evaluate, NoRuleFired::MidRange);
    let (c, st) = ev.eval(&[45.0, 0.0]).unwrap();
    assert_eq!(st.inputs_out_of_range, 0b01);
    assert_ne!(c, b);
    let er = e.with_policies(OutOfRange::Error, NoRuleFired::MidRange);
    assert!(er.eval(&[45.0, 0.0]).is_err());
    assert!(e.eval(&[f64::NAN, 0.0]).is_err());
}

/// Evenly spaced Gaussians are evaluated by a ratio recurrence (3 `exp` per input); the same
/// sets written as Gaussian2 with equal flanks take the direct path. They must agree, also far
/// outside the ranges (policy Evaluate).
#[test]
fn gaussian_recurrence_matches_direct_evaluation() {
    use antisway_fuzzy::{Engine, Membership, NoRuleFired, OutOfRange};
    let fast =
        fuzzy_pid(DkdTable::Classic).with_policies(OutOfRange::Evaluate, NoRuleFired::MidRange);
    let mut spec = fast.spec().clone();
    for v in &mut spec.inputs {
        for t in &mut v.terms {
            if let Membership::Gaussian { mean, sigma } = t.membership {
                t.membership = Membership::Gaussian2 {
                    mean_left: mean,
                    sigma_left: sigma,
                    mean_right: mean,
                    sigma_right: sigma,
                };
            }
        }
    }
    let direct = Engine::new(spec).unwrap();
    let mut worst = 0.0f64;
    for i in 0..=40 {
        for j in 0..=40 {
            let x = [
                -60.0 + 3.0 * i as f64 + 0.123,
                -30.0 + 1.5 * j as f64 - 0.071,
            ];
            let (a, _) = fast.eval(&x).unwrap();
            let (b, _) = direct.eval(&x).unwrap();
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).abs());
            }
        }
    }
    assert!(worst < 1e-12, "worst {worst}");
}
