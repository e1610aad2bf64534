//! Each membership function, norm and defuzzifier against values computed by hand
//! (the arithmetic is in the comments).
use antisway_fuzzy::*;

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
}

#[test]
fn membership_functions() {
    let tri = Membership::Triangle {
        a: 0.0,
        b: 1.0,
        c: 3.0,
    };
    for (x, y) in [
        (-1.0, 0.0),
        (0.0, 0.0),
        (0.5, 0.5),
        (1.0, 1.0),
        (2.0, 0.5),
        (3.0, 0.0),
        (4.0, 0.0),
    ] {
        close(tri.eval(x), y, 1e-15);
    }
    let trap = Membership::Trapezoid {
        a: 0.0,
        b: 1.0,
        c: 2.0,
        d: 4.0,
    };
    for (x, y) in [(0.5, 0.5), (1.5, 1.0), (3.0, 0.5), (5.0, 0.0)] {
        close(trap.eval(x), y, 1e-15);
    }
    // exp(-(3-1)^2 / (2·2^2)) = exp(-0.5)
    close(
        Membership::Gaussian {
            mean: 1.0,
            sigma: 2.0,
        }
        .eval(3.0),
        (-0.5f64).exp(),
        1e-15,
    );
    let g2 = Membership::Gaussian2 {
        mean_left: 0.0,
        sigma_left: 1.0,
        mean_right: 2.0,
        sigma_right: 0.5,
    };
    close(g2.eval(-1.0), (-0.5f64).exp(), 1e-15); // left flank
    close(g2.eval(1.0), 1.0, 0.0); // plateau
    close(g2.eval(3.0), (-2.0f64).exp(), 1e-15); // 1/(2·0.25)
                                                 // 1/(1+|x/2|^2)
    let bell = Membership::Bell {
        center: 0.0,
        width: 2.0,
        slope: 1.0,
    };
    close(bell.eval(2.0), 0.5, 1e-15);
    close(bell.eval(4.0), 0.2, 1e-15);
    let sig = Membership::Sigmoid {
        inflection: 1.0,
        slope: 2.0,
    };
    close(sig.eval(1.0), 0.5, 1e-15);
    close(sig.eval(2.0), 1.0 / (1.0 + (-2.0f64).exp()), 1e-15);
    // S on [0, 2]: 2·(x/2)^2 below the middle, 1 − 2·((x−2)/2)^2 above.
    let s = Membership::SShape {
        start: 0.0,
        end: 2.0,
    };
    for (x, y) in [
        (-1.0, 0.0),
        (0.5, 0.125),
        (1.0, 0.5),
        (1.5, 0.875),
        (3.0, 1.0),
    ] {
        close(s.eval(x), y, 1e-15);
    }
    close(
        Membership::ZShape {
            start: 0.0,
            end: 2.0,
        }
        .eval(0.5),
        0.875,
        1e-15,
    );
    let pi = Membership::PiShape {
        a: 0.0,
        b: 2.0,
        c: 4.0,
        d: 6.0,
    };
    for (x, y) in [(1.0, 0.5), (3.0, 1.0), (5.0, 0.5), (7.0, 0.0)] {
        close(pi.eval(x), y, 1e-15);
    }
    close(Membership::Constant { value: 0.3 }.eval(12.0), 0.3, 0.0);
    // 2·1 − 1·3 + 0.5
    close(
        Membership::Linear {
            coefficients: vec![2.0, -1.0, 0.5],
        }
        .crisp_value(&[1.0, 3.0]),
        -0.5,
        1e-15,
    );
    assert!(Membership::Triangle {
        a: 1.0,
        b: 0.0,
        c: 2.0
    }
    .validate()
    .is_err());
    assert!(Membership::Gaussian {
        mean: 0.0,
        sigma: 0.0
    }
    .validate()
    .is_err());
}

#[test]
fn norms() {
    let (a, b) = (0.3, 0.8);
    let t = |n: TNorm, x: f64, y: f64| n.apply(x, y);
    close(t(TNorm::Minimum, a, b), 0.3, 0.0);
    close(t(TNorm::AlgebraicProduct, a, b), 0.24, 1e-15);
    close(t(TNorm::BoundedDifference, a, b), 0.1, 1e-15);
    close(t(TNorm::DrasticProduct, a, b), 0.0, 0.0);
    close(t(TNorm::DrasticProduct, 1.0, a), 0.3, 0.0);
    close(t(TNorm::EinsteinProduct, a, b), 0.24 / 1.14, 1e-15); // ab / (2 − (a + b − ab))
    close(t(TNorm::HamacherProduct, a, b), 0.24 / 0.86, 1e-15); // ab / (a + b − ab)
    close(t(TNorm::HamacherProduct, 0.0, 0.0), 0.0, 0.0);
    close(t(TNorm::NilpotentMinimum, a, b), 0.3, 0.0); // a + b > 1
    close(t(TNorm::NilpotentMinimum, 0.3, 0.6), 0.0, 0.0);
    let s = |n: SNorm, x: f64, y: f64| n.apply(x, y);
    close(s(SNorm::Maximum, a, b), 0.8, 0.0);
    close(s(SNorm::AlgebraicSum, a, b), 0.86, 1e-15);
    close(s(SNorm::BoundedSum, a, b), 1.0, 0.0);
    close(s(SNorm::NormalizedSum, a, b), 1.0, 1e-15);
    close(s(SNorm::NormalizedSum, 0.2, 0.3), 0.5, 1e-15);
    close(s(SNorm::DrasticSum, a, b), 1.0, 0.0);
    close(s(SNorm::DrasticSum, 0.0, a), 0.3, 0.0);
    close(s(SNorm::EinsteinSum, a, b), 1.1 / 1.24, 1e-15);
    close(s(SNorm::HamacherSum, a, b), 0.62 / 0.76, 1e-15); // (a + b − 2ab) / (1 − ab)
    close(s(SNorm::NilpotentMaximum, a, b), 1.0, 0.0);
    close(s(SNorm::NilpotentMaximum, 0.2, 0.3), 0.3, 0.0);
    close(s(SNorm::UnboundedSum, a, b), 1.1, 1e-15);
    for n in TNorm::ALL {
        assert_eq!(TNorm::from_name(n.name()), Some(n));
        close(n.apply(1.0, 0.7), 0.7, 1e-15); // 1 is the identity of every T-norm
    }
    for n in SNorm::ALL {
        assert_eq!(SNorm::from_name(n.name()), Some(n));
        close(n.apply(0.0, 0.7), 0.7, 1e-15); // 0 is the identity of every S-norm
    }
}

/// Input x ∈ [0, 1] with lo = Triangle(−1, 0, 1), hi = Triangle(0, 1, 2); output y ∈ [0, 10].
fn engine(out_terms: Vec<Term>, rules: Vec<(usize, usize)>, d: Defuzzifier) -> Engine {
    let input = InputVariable::new(
        "x",
        0.0,
        1.0,
        vec![
            Term::new(
                "lo",
                Membership::Triangle {
                    a: -1.0,
                    b: 0.0,
                    c: 1.0,
                },
            ),
            Term::new(
                "hi",
                Membership::Triangle {
                    a: 0.0,
                    b: 1.0,
                    c: 2.0,
                },
            ),
        ],
    );
    let mut output = OutputVariable::new("y", 0.0, 10.0, out_terms);
    output.defuzzifier = d;
    let rules = rules
        .into_iter()
        .map(|(i, o)| Rule {
            antecedent: Antecedent::is(0, i),
            consequents: vec![Consequent {
                output: 0,
                term: o,
                negated: false,
            }],
            weight: 1.0,
        })
        .collect();
    Engine::new(EngineSpec {
        name: "hand".into(),
        description: String::new(),
        inputs: vec![input],
        outputs: vec![output],
        rule_blocks: vec![RuleBlock::new(rules)],
        out_of_range: OutOfRange::Clamp,
        no_rule_fired: NoRuleFired::MidRange,
        activation_threshold: 0.0,
    })
    .unwrap()
}

fn two_terms(d: Defuzzifier) -> Engine {
    engine(
        vec![
            Term::new(
                "A",
                Membership::Triangle {
                    a: 0.0,
                    b: 2.0,
                    c: 4.0,
                },
            ),
            Term::new(
                "B",
                Membership::Triangle {
                    a: 2.0,
                    b: 4.0,
                    c: 6.0,
                },
            ),
        ],
        vec![(0, 0), (1, 1)],
        d,
    )
}

fn y(e: &Engine, x: f64) -> f64 {
    e.eval(&[x]).unwrap().0[0]
}

/// x = 0.25 fires A at 0.75 and B at 0.25. The envelope is: rise x/2 on [0, 1.5], 0.75 on
/// [1.5, 2.5], (4 − x)/2 on [2.5, 3.5], 0.25 on [3.5, 5.5], fall to 0 at 6. Area 2.375,
/// moment 6.125, centroid 49/19; the maximum 0.75 spans [1.5, 2.5]; half the area (1.1875) is
/// reached at 1.5 + (1.1875 − 0.5625)/0.75 = 7/3.
#[test]
fn exact_defuzzifiers_on_two_clipped_triangles() {
    use Sampling::Exact;
    close(
        y(&two_terms(Defuzzifier::Centroid(Exact)), 0.25),
        49.0 / 19.0,
        1e-14,
    );
    close(
        y(&two_terms(Defuzzifier::Bisector(Exact)), 0.25),
        7.0 / 3.0,
        1e-14,
    );
    close(
        y(&two_terms(Defuzzifier::SmallestOfMaximum(Exact)), 0.25),
        1.5,
        1e-14,
    );
    close(
        y(&two_terms(Defuzzifier::LargestOfMaximum(Exact)), 0.25),
        2.5,
        1e-14,
    );
    close(
        y(&two_terms(Defuzzifier::MeanOfMaximum(Exact)), 0.25),
        2.0,
        1e-14,
    );
}

/// Same set sampled at x = 0, 1, ..., 10: μ = 0, .5, .75, .5, .25, .25, 0 ... so
/// Σxμ/Σμ = 5.75/2.25 (MATLAB's rule); the straight-line interpolation through those samples
/// has area 2.25 and moment 5.75 too (scikit-fuzzy's rule). Midpoints 0.5, 1.5, ...: μ = .25,
/// .75, .75, .25, .25, .25, 0 ... so Σxμ/Σμ = 6.5/2.5 (fuzzylite's rule).
#[test]
fn sampled_centroids() {
    close(
        y(
            &two_terms(Defuzzifier::Centroid(Sampling::Samples(11))),
            0.25,
        ),
        5.75 / 2.25,
        1e-14,
    );
    close(
        y(
            &two_terms(Defuzzifier::Centroid(Sampling::Trapezoidal(11))),
            0.25,
        ),
        5.75 / 2.25,
        1e-14,
    );
    close(
        y(
            &two_terms(Defuzzifier::Centroid(Sampling::Midpoints(10))),
            0.25,
        ),
        2.6,
        1e-14,
    );
    // MATLAB bisector: running sums 0, .5, 1.25 ≥ 2.25/2 at x = 2.
    close(
        y(
            &two_terms(Defuzzifier::Bisector(Sampling::Samples(11))),
            0.25,
        ),
        2.0,
        0.0,
    );
    // Sampled maxima: 0.75 at x = 2 only (MATLAB grid); at 1.5 and 2.5 (midpoints).
    close(
        y(
            &two_terms(Defuzzifier::MeanOfMaximum(Sampling::Samples(11))),
            0.25,
        ),
        2.0,
        0.0,
    );
    close(
        y(
            &two_terms(Defuzzifier::SmallestOfMaximum(Sampling::Midpoints(10))),
            0.25,
        ),
        1.5,
        0.0,
    );
    close(
        y(
            &two_terms(Defuzzifier::LargestOfMaximum(Sampling::Midpoints(10))),
            0.25,
        ),
        2.5,
        0.0,
    );
}

/// A triangle with a vertical left edge, μ = (4 − y)/4 on [0, 4], clipped at 0.5 (x = 0.5):
/// plateau on [0, 2] then a ramp; area 1.5, moment 1 + 4/3, centroid 14/9; bisector at 1.5.
/// Unclipped (x = 0): centroid 4/3, bisector 4 − √8.
#[test]
fn vertical_edge_triangle() {
    let mk = |d| {
        engine(
            vec![Term::new(
                "A",
                Membership::Triangle {
                    a: 0.0,
                    b: 0.0,
                    c: 4.0,
                },
            )],
            vec![(0, 0)],
            d,
        )
    };
    close(
        y(&mk(Defuzzifier::Centroid(Sampling::Exact)), 0.5),
        14.0 / 9.0,
        1e-14,
    );
    close(
        y(&mk(Defuzzifier::Bisector(Sampling::Exact)), 0.5),
        1.5,
        1e-14,
    );
    close(
        y(&mk(Defuzzifier::Centroid(Sampling::Exact)), 0.0),
        4.0 / 3.0,
        1e-14,
    );
    close(
        y(&mk(Defuzzifier::Bisector(Sampling::Exact)), 0.0),
        4.0 - 8f64.sqrt(),
        1e-14,
    );
    close(
        y(&mk(Defuzzifier::SmallestOfMaximum(Sampling::Exact)), 0.5),
        0.0,
        0.0,
    );
    close(
        y(&mk(Defuzzifier::LargestOfMaximum(Sampling::Exact)), 0.5),
        2.0,
        1e-14,
    );
}

/// Product implication and non-maximum aggregation go through other code paths; they must
/// agree with a very fine straight-line integration.
#[test]
fn other_implications_and_aggregations_agree_with_fine_integration() {
    for (imp, agg) in [
        (TNorm::AlgebraicProduct, SNorm::Maximum),
        (TNorm::Minimum, SNorm::AlgebraicSum),
        (TNorm::Minimum, SNorm::BoundedSum),
        (TNorm::EinsteinProduct, SNorm::Maximum),
    ] {
        let mut spec = two_terms(Defuzzifier::Centroid(Sampling::Exact)).into_spec();
        spec.rule_blocks[0].implication = imp;
        spec.outputs[0].aggregation = agg;
        let exact = Engine::new(spec).unwrap();
        let fine = exact.with_sampling(Sampling::Trapezoidal(400_001)).unwrap();
        for x in [0.0, 0.25, 0.6, 1.0] {
            close(y(&exact, x), y(&fine, x), 1e-8);
        }
    }
}

/// Sugeno: x = 0.25 fires rule 1 (z = 1) at 0.75 and rule 2 (z = 4x + 1 = 2, weight 0.5) at
/// 0.125: weighted average (0.75 + 0.25)/0.875, weighted sum 1.0.
#[test]
fn sugeno_weighted_average_and_sum() {
    for (d, expected) in [
        (Defuzzifier::WeightedAverage, 1.0 / 0.875),
        (Defuzzifier::WeightedSum, 1.0),
    ] {
        let mut spec = engine(
            vec![
                Term::new("one", Membership::Constant { value: 1.0 }),
                Term::new(
                    "lin",
                    Membership::Linear {
                        coefficients: vec![4.0, 1.0],
                    },
                ),
            ],
            vec![(0, 0), (1, 1)],
            d,
        )
        .into_spec();
        spec.outputs[0].aggregation = SNorm::UnboundedSum;
        spec.rule_blocks[0].rules[1].weight = 0.5;
        let e = Engine::new(spec).unwrap();
        close(y(&e, 0.25), expected, 1e-15);
    }
}

/// `not` and `or`: with x = 0.25, "x is not lo" = 0.25 and "lo or hi" = max(.75, .25).
#[test]
fn not_and_or() {
    let mut spec = two_terms(Defuzzifier::MeanOfMaximum(Sampling::Exact)).into_spec();
    spec.rule_blocks[0].rules = vec![Rule {
        antecedent: Antecedent::Is {
            input: 0,
            term: 0,
            negated: true,
        },
        consequents: vec![Consequent {
            output: 0,
            term: 0,
            negated: false,
        }],
        weight: 1.0,
    }];
    // A clipped at 0.25: plateau [0.5, 3.5], mean of maximum 2.
    let e = Engine::new(spec.clone()).unwrap();
    close(y(&e, 0.25), 2.0, 1e-14);
    spec.rule_blocks[0].rules[0].antecedent = Antecedent::is(0, 0).or(Antecedent::is(0, 1));
    spec.outputs[0].defuzzifier = Defuzzifier::SmallestOfMaximum(Sampling::Exact);
    // A clipped at 0.75: plateau starts at 1.5.
    close(y(&Engine::new(spec).unwrap(), 0.25), 1.5, 1e-14);
}

/// Nothing fires when the input set does not cover x: each policy, never NaN.
#[test]
fn no_rule_fired_policies() {
    let input = InputVariable::new(
        "x",
        0.0,
        10.0,
        vec![Term::new(
            "lo",
            Membership::Triangle {
                a: 0.0,
                b: 1.0,
                c: 2.0,
            },
        )],
    );
    let mut output = OutputVariable::new(
        "y",
        0.0,
        10.0,
        vec![Term::new(
            "A",
            Membership::Triangle {
                a: 0.0,
                b: 2.0,
                c: 4.0,
            },
        )],
    );
    output.default_value = Some(7.0);
    let spec = EngineSpec {
        name: "gap".into(),
        description: String::new(),
        inputs: vec![input],
        outputs: vec![output],
        rule_blocks: vec![RuleBlock::new(vec![Rule {
            antecedent: Antecedent::is(0, 0),
            consequents: vec![Consequent {
                output: 0,
                term: 0,
                negated: false,
            }],
            weight: 1.0,
        }])],
        out_of_range: OutOfRange::Clamp,
        no_rule_fired: NoRuleFired::MidRange,
        activation_threshold: 0.0,
    };
    let e = Engine::new(spec).unwrap();
    let (v, st) = e.eval(&[5.0]).unwrap();
    assert_eq!((v[0], st.outputs_defaulted), (5.0, 1));
    let (v, _) = e
        .with_policies(OutOfRange::Clamp, NoRuleFired::DefaultValue)
        .eval(&[5.0])
        .unwrap();
    assert_eq!(v[0], 7.0);
    let err = e
        .with_policies(OutOfRange::Clamp, NoRuleFired::Error)
        .eval(&[5.0])
        .unwrap_err();
    assert_eq!(err, EvalError::NoRuleFired { output: 0 });
    for d in [
        Sampling::Samples(101),
        Sampling::Midpoints(100),
        Sampling::Trapezoidal(101),
    ] {
        let (v, st) = e.with_sampling(d).unwrap().eval(&[5.0]).unwrap();
        assert_eq!((v[0], st.outputs_defaulted), (5.0, 1));
    }
    // Fired: a normal value and a clean status.
    let (v, st) = e.eval(&[1.0]).unwrap();
    assert!(st.is_clean());
    close(v[0], 2.0, 1e-14);
}

#[test]
fn wrong_lengths_and_bad_definitions_are_errors() {
    let e = two_terms(Defuzzifier::Centroid(Sampling::Exact));
    let mut out = [0.0; 2];
    let mut s = e.scratch();
    assert_eq!(
        e.process_with(&mut s, &[0.1, 0.2], &mut out[..1]),
        Err(EvalError::InputCount {
            expected: 1,
            got: 2
        })
    );
    assert_eq!(
        e.process_with(&mut s, &[0.1], &mut out),
        Err(EvalError::OutputCount {
            expected: 1,
            got: 2
        })
    );
    let other = antisway_fuzzy::paper::fuzzy_pid(Default::default());
    assert_eq!(
        e.process_with(&mut other.scratch(), &[0.1], &mut out[..1]),
        Err(EvalError::ForeignScratch)
    );
    let mut spec = e.into_spec();
    spec.rule_blocks[0].rules[0].consequents[0].term = 5;
    assert!(matches!(
        Engine::new(spec.clone()),
        Err(BuildError::BadRule { .. })
    ));
    spec.rule_blocks[0].rules[0].consequents[0].term = 0;
    spec.inputs[0].maximum = f64::NAN;
    assert!(matches!(
        Engine::new(spec),
        Err(BuildError::BadRange { .. })
    ));
}

#[test]
fn eval_errors_can_name_the_variables() {
    use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
    let engine =
        fuzzy_pid(DkdTable::AsPrinted).with_policies(OutOfRange::Error, NoRuleFired::Error);
    let err = engine.eval(&[100.0, 0.0]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "input 0 = 100 is outside its range [-30, 30]"
    );
    assert_eq!(
        err.named(&engine).to_string(),
        "input `e` = 100 is outside its range [-30, 30]"
    );
    let err = EvalError::NonFiniteInput { index: 1 };
    assert_eq!(
        err.named(&engine).to_string(),
        "input `ec` is not a finite number"
    );
    let err = EvalError::NoRuleFired { output: 2 };
    assert_eq!(
        err.named(&engine).to_string(),
        "no rule fired for output `dKd`"
    );
    // An index the engine does not have falls back to the numbered message.
    let err = EvalError::NoRuleFired { output: 9 };
    assert_eq!(err.named(&engine).to_string(), "no rule fired for output 9");
}

#[test]
fn engines_without_terms_or_rules_are_refused() {
    use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
    let spec = fuzzy_pid(DkdTable::AsPrinted).into_spec();
    let mut no_terms = spec.clone();
    no_terms.outputs[2].terms.clear();
    assert_eq!(
        Engine::new(no_terms).unwrap_err(),
        BuildError::NoTerms("dKd".into())
    );
    let mut no_rules = spec.clone();
    no_rules.rule_blocks[0].rules.clear();
    assert_eq!(Engine::new(no_rules).unwrap_err(), BuildError::NoRules);
    let mut no_blocks = spec;
    no_blocks.rule_blocks.clear();
    assert_eq!(Engine::new(no_blocks).unwrap_err(), BuildError::NoRules);
}
