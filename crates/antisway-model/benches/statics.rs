//! The statics the controllers call at 1 kHz: the warm-started zero-offset solve (one sample
//! of a moving rear arm), a cold solve, and the forward rest pose.
//!
//! cargo bench -p antisway-model --bench statics
use antisway_model::{Loads, Robot};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn statics(c: &mut Criterion) {
    let r = Robot::paper();
    let t5 = 30f64.to_radians();
    // A tailwind at the box centre, without and with friction.
    let wind_and_friction = |wind_force: f64| Loads {
        wind_force,
        friction_torque: 0.2,
        ..Loads::NONE
    };
    let prev = r
        .forearm_pitch_for_zero_offset(t5, Loads::wind(5.0), 0.0)
        .expect("solvable");
    // The next sample of a 20°/s rear-arm motion at 1 kHz.
    let next = t5 + 20f64.to_radians() * 1e-3;
    c.bench_function("zero_offset_solution warm (1 ms step)", |b| {
        b.iter(|| {
            r.zero_offset_solution(
                black_box(next),
                Loads::wind(black_box(5.0)),
                black_box(prev),
            )
            .expect("solvable")
        })
    });
    c.bench_function("zero_offset_solution cold (guess 0)", |b| {
        b.iter(|| {
            r.zero_offset_solution(black_box(next), Loads::wind(black_box(5.0)), black_box(0.0))
                .expect("solvable")
        })
    });
    c.bench_function("static_equilibrium", |b| {
        b.iter(|| {
            let loads = wind_and_friction(black_box(5.0));
            r.static_equilibrium(black_box(0.1), black_box(t5), loads)
                .expect("rest pose")
        })
    });
    c.bench_function("solve_offset_implicit (Eq. 9 bracketing)", |b| {
        b.iter(|| {
            let loads = wind_and_friction(black_box(5.0));
            r.solve_offset_implicit(black_box(0.1), black_box(t5), loads)
                .expect("rest pose")
        })
    });
}

criterion_group!(benches, statics);
criterion_main!(benches);
