//! One full `reproduce` study (7 controllers × 5 cases, 41.05 s crossings at 1 kHz, in
//! parallel), without recording the time series; output writing excluded. `per_run` prints
//! the time of each run alone.
use antisway_experiments::{reproduce, ReproduceOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("reproduce");
    g.sample_size(10);
    let opts = ReproduceOptions {
        record: false,
        ..Default::default()
    };
    g.bench_function("study", |b| b.iter(|| black_box(reproduce(&opts).unwrap())));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    targets = bench
}
criterion_main!(benches);
