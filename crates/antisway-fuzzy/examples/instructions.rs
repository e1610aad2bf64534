//! Instruction counts per evaluation (load-independent, unlike wall time):
//!   cargo build --release -p antisway-fuzzy --example instructions
//!   for n in 0 2000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/instructions exact $n; done   # (also: matlab_101, fuzzylite_100, compiled, none)
//! per evaluation = (Ir[2000] − Ir[0] − (Ir_none[2000] − Ir_none[0])) / 2000.
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::{CompiledSurface, Sampling};
use std::hint::black_box;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("exact");
    let n: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(20000);
    let pts: Vec<[f64; 2]> = (0..64)
        .map(|k| {
            let t = k as f64 * 0.7;
            [29.0 * (t * 0.37).sin(), 14.0 * (t * 0.53).cos()]
        })
        .collect();
    let base = fuzzy_pid(DkdTable::AsPrinted);
    let engine = match mode {
        "matlab_101" => base.with_sampling(Sampling::Samples(101)).unwrap(),
        "fuzzylite_100" => base.with_sampling(Sampling::Midpoints(100)).unwrap(),
        _ => base.clone(),
    };
    let surface = CompiledSurface::compile(&base, 121, 121).unwrap();
    let mut s = engine.scratch();
    let mut out = [0.0; 3];
    let mut acc = 0.0;
    for k in 0..n {
        let p = black_box(&pts[k & 63]);
        match mode {
            "none" => out[0] = p[0],
            "compiled" => {
                surface.process(p[0], p[1], &mut out).unwrap();
            }
            _ => {
                engine.process_with(&mut s, p, &mut out).unwrap();
            }
        }
        acc += out[0];
    }
    println!("{mode} {n} {acc}");
}
