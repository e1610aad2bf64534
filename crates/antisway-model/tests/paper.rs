//! The first-principles balance reduces to the paper's printed Eq. 10–11 coefficients, and
//! the printed (rounded) Eq. 11 is a trap.
use antisway_model::paper::{
    coefficients, eq11_offset, printed_eq11_offset, Eq11Constants, PRINTED,
};
use antisway_model::{Loads, Robot};

#[test]
fn computed_coefficients_equal_the_printed_eq10_values() {
    let r = Robot::paper();
    for (c, printed) in coefficients(&r).iter().zip(PRINTED) {
        let scale = 10f64.powi(c.printed_decimals as i32);
        let rounded = (c.value * scale).round() / scale;
        println!(
            "{:<40} {:<26} computed {:>12.6}  printed {:>10}",
            c.role, c.formula, c.value, printed
        );
        if c.formula == "g·(l6·(m3 + m5) + m2·l7)" {
            // 9.8·12.534 = 122.8332: the paper summed already-rounded terms,
            // 119.56·0.61 + 24.5·0.61 + 34.957 = 122.8336 → 122.834.
            assert!((rounded - 122.833).abs() < 1e-9, "{rounded}");
            let paper_sum = 119.56 * 0.61 + 24.5 * 0.61 + 34.957;
            assert!(((paper_sum * 1e3f64).round() / 1e3 - printed).abs() < 1e-9);
        } else {
            assert!(
                (rounded - printed).abs() < 0.5 / scale + 1e-12,
                "{}: computed {} printed {}",
                c.formula,
                c.value,
                printed
            );
        }
    }
}

#[test]
fn the_printed_constants_put_a_false_offset_at_the_symmetric_pose() {
    let r = Robot::paper();
    let exact = r.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
    let printed = printed_eq11_offset(0.0, 0.0, 0.0, 0.0).unwrap();
    println!(
        "symmetric pose: model δ = {:.4} mm, printed Eq. 11 δ = {:.4} mm",
        exact.body_offset * 1e3,
        printed * 1e3
    );
    assert!(exact.body_offset.abs() < 1e-15);
    assert!(printed > 0.008 && printed < 0.012, "{printed}");
}

#[test]
fn printed_eq11_agrees_with_the_model_where_its_traps_do_not_bite() {
    // Away from the symmetric pose with θ1 > 0 the rounding matters little but still shows.
    let r = Robot::paper();
    let t1 = 20f64.to_radians();
    let t5 = 30f64.to_radians();
    let exact = r
        .static_equilibrium(t1, t5, Loads::NONE)
        .unwrap()
        .body_offset;
    let printed = printed_eq11_offset(t1, t5, 0.0, 0.0).unwrap();
    assert!((exact - printed).abs() < 0.004, "{exact} vs {printed}");
    // For θ1 < 0 the unsigned arccos takes the wrong branch: centimetres off.
    let exact = r
        .static_equilibrium(-t1, t5, Loads::NONE)
        .unwrap()
        .body_offset;
    let printed = printed_eq11_offset(-t1, t5, 0.0, 0.0).unwrap();
    println!(
        "θ1 = -20°, θ5 = 30°: model δ = {:.2} mm, printed Eq. 11 δ = {:.2} mm",
        exact * 1e3,
        printed * 1e3
    );
    assert!((exact - printed).abs() > 0.05, "{exact} vs {printed}");
}

#[test]
fn first_principles_torque_is_eq10_with_the_computed_coefficients() {
    // The centroid path (kinematics: gravity_torque, wind_torque) against Eq. 10 written with
    // the coefficients computed above (unrounded), Eq. 6 with its arccos made signed.
    let r = Robot::paper();
    let c: Vec<f64> = coefficients(&r).iter().map(|c| c.value).collect();
    let (m3g, m5g, m1g, m2gl7, l3, l5, l6, l8c, l8k, nc, den) = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10],
    );
    let mut seed = 12345u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    for _ in 0..200 {
        let (t1, t5, phi, f, m) = (
            uniform(-1.0, 1.0),
            uniform(-1.0, 1.0),
            uniform(-0.5, 0.5),
            uniform(-15.0, 15.0),
            uniform(-2.0, 2.0),
        );
        let pose = antisway_model::Pose {
            forearm_pitch: t1,
            rear_pitch: t5,
            body_tilt: phi,
        };
        let first_principles = r.gravity_torque(&pose) + r.wind_torque(&pose, f, 0.0) + m;
        let l8 = (l8c + l8k * t1.cos()).sqrt();
        let gamma = ((l8k * t1.cos() + nc) / (den * l8)).clamp(-1.0, 1.0).acos() * t1.signum();
        let delta = r.body_offset(&pose);
        let beta = (delta / l8).asin();
        assert!((phi - (gamma - beta)).abs() < 1e-12, "Eq. 6: φ = γ − β");
        let (s1, s5) = ((t1 - phi).sin(), (t5 - phi).sin());
        // Eq. 10: left side (rear arm, rear wheel, wind) minus right side (friction, box, forearm).
        let left = m3g * (l3 * s5 - l6 * s1) + m5g * (l5 * s5 - l6 * s1) + f * l8 * beta.cos();
        let right = m + m1g * delta + m2gl7 * s1;
        assert!(
            (first_principles - (right - left)).abs() < 1e-11,
            "{first_principles} vs {}",
            right - left
        );
    }
}

#[test]
fn eq11_with_exact_constants_and_signed_arccos_is_the_model() {
    let r = Robot::paper();
    let exact = Eq11Constants::from_robot(&r);
    for (t1, t5, f, m) in [
        (-0.3, 0.5, 5.0, 0.2),
        (0.2, 0.1, -8.0, -0.5),
        (-0.05, 0.0, 0.0, 0.0),
    ] {
        let model = r
            .static_equilibrium(
                t1,
                t5,
                Loads {
                    wind_force: f,
                    friction_torque: m,
                    ..Loads::NONE
                },
            )
            .unwrap()
            .body_offset;
        let signed = eq11_offset(&exact, true, t1, t5, f, m).unwrap();
        assert!((model - signed).abs() < 1e-12, "{model} vs {signed}");
        // The paper's unsigned arccos alone (exact constants) is wrong for θ1 < 0 only.
        let unsigned = eq11_offset(&exact, false, t1, t5, f, m).unwrap();
        if t1 < 0.0 {
            assert!((model - unsigned).abs() > 1e-3, "{model} vs {unsigned}");
        } else {
            assert!((model - unsigned).abs() < 1e-12);
        }
    }
}
