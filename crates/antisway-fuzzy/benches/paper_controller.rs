//! One evaluation of the paper controller (2 inputs, 49 rules, 3 outputs):
//! `cargo bench -p antisway-fuzzy --bench paper_controller`
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::{CompiledSurface, Sampling};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// Inputs cycle over a fixed set so branch prediction cannot learn one point.
fn inputs() -> Vec<[f64; 2]> {
    (0..64)
        .map(|k| {
            let t = k as f64 * 0.7;
            [29.0 * (t * 0.37).sin(), 14.0 * (t * 0.53).cos()]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let pts = inputs();
    let mut g = c.benchmark_group("paper_fuzzy_pid");
    let cases = [
        ("exact", Sampling::Exact),
        ("matlab_101", Sampling::Samples(101)),
        ("fuzzylite_100", Sampling::Midpoints(100)),
    ];
    for (name, sampling) in cases {
        let engine = fuzzy_pid(DkdTable::AsPrinted)
            .with_sampling(sampling)
            .unwrap();
        let mut scratch = engine.scratch();
        let mut out = [0.0; 3];
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) & 63;
                engine
                    .process_with(&mut scratch, black_box(&pts[k]), &mut out)
                    .unwrap();
                black_box(out)
            })
        });
    }
    let engine = fuzzy_pid(DkdTable::AsPrinted);
    let surface = CompiledSurface::compile(&engine, 121, 121).unwrap();
    let mut out = [0.0; 3];
    let mut k = 0;
    g.bench_function("compiled_surface_121", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            let p = black_box(&pts[k]);
            surface.process(p[0], p[1], &mut out).unwrap();
            black_box(out)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
