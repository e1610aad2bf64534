//! antisway against pyfuzzylite and scikit-fuzzy on the paper controller. The CSVs in
//! tests/data were written by tools/fuzzy_reference.py (see tests/data/README.md).
//! `cargo test -p antisway-fuzzy --test reference -- --nocapture` prints the worst differences.
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::{Engine, Sampling};

fn load(name: &str) -> Vec<[f64; 5]> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("e,ec,dKp,dKi,dKd"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

/// Largest |antisway − reference| over all rows and outputs.
fn worst(engine: &Engine, name: &str) -> f64 {
    let rows = load(name);
    assert!(rows.len() > 200, "{name}: only {} rows", rows.len());
    let mut w = 0.0f64;
    for r in &rows {
        let (out, _) = engine.eval(&[r[0], r[1]]).unwrap();
        for k in 0..3 {
            w = w.max((out[k] - r[2 + k]).abs());
        }
    }
    println!(
        "{name}: worst |difference| = {w:.3e} over {} rows",
        rows.len()
    );
    w
}

#[test]
fn pyfuzzylite_centroid_100_same_discretization() {
    for (dkd, stem) in [
        (DkdTable::AsPrinted, "paper_fuzzy_pid"),
        (DkdTable::Classic, "paper_fuzzy_pid_classic_dkd"),
    ] {
        let e = fuzzy_pid(dkd)
            .with_sampling(Sampling::Midpoints(100))
            .unwrap();
        assert!(worst(&e, &format!("{stem}.pyfuzzylite_centroid100.csv")) < 1e-9);
    }
}

#[test]
fn pyfuzzylite_centroid_100000_vs_exact() {
    let e = fuzzy_pid(DkdTable::AsPrinted);
    assert!(worst(&e, "paper_fuzzy_pid.pyfuzzylite_centroid100000.csv") < 1e-6);
}

#[test]
fn skfuzzy_defuzz_101_same_discretization() {
    let e = fuzzy_pid(DkdTable::AsPrinted)
        .with_sampling(Sampling::Trapezoidal(101))
        .unwrap();
    assert!(worst(&e, "paper_fuzzy_pid.skfuzzy_defuzz101.csv") < 1e-9);
}

#[test]
fn skfuzzy_control_system_100001_vs_exact() {
    let e = fuzzy_pid(DkdTable::AsPrinted);
    assert!(worst(&e, "paper_fuzzy_pid.skfuzzy_controlsystem100001.csv") < 1e-6);
}

#[test]
fn matlab_rule_101_same_discretization() {
    let e = fuzzy_pid(DkdTable::AsPrinted)
        .with_sampling(Sampling::Samples(101))
        .unwrap();
    assert!(worst(&e, "paper_fuzzy_pid.numpy_matlab_rule101.csv") < 1e-9);
}

/// How far each tool's own discretization is from the exact centroid (for docs/fuzzy.md).
#[test]
fn discretization_error_of_each_rule_is_visible() {
    let exact = fuzzy_pid(DkdTable::AsPrinted);
    let w100 = worst(&exact, "paper_fuzzy_pid.pyfuzzylite_centroid100.csv");
    let w101 = worst(&exact, "paper_fuzzy_pid.numpy_matlab_rule101.csv");
    let wsk = worst(&exact, "paper_fuzzy_pid.skfuzzy_defuzz101.csv");
    // The coarse rules are measurably different from the exact centroid (else the parity
    // tests above would prove nothing about the discretization).
    assert!(
        w100 > 1e-5 && w101 > 1e-5 && wsk > 1e-5,
        "{w100} {w101} {wsk}"
    );
}
