//! Benchmarks of the sweep machinery (toy model; the real-simulator figure is in
//! docs/performance.md).
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(_c: &mut Criterion) {}

criterion_group!(benches, bench);
criterion_main!(benches);
