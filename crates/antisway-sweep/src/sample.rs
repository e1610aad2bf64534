//! Drawing the sampled scenarios of a sweep.

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::weighted::WeightedIndex;
use rand_distr::{Distribution as _, LogNormal, Normal, Uniform};

use crate::seed;
use crate::spec::{Distribution, SweepSpec, Value};

/// One sampled scenario: the drawn value of every spec parameter, in the spec's (sorted) order.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Index of the sample in the sweep (0-based).
    pub index: u64,
    /// Seed for the simulator's own random processes (turbulence, sensor noise); the same for
    /// every controller.
    pub simulation_seed: u64,
    /// (parameter name, value), sorted by name.
    pub values: Vec<(String, Value)>,
}

impl Sample {
    /// The value of a parameter, if the spec samples it.
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The numeric value of a parameter; Err if it was sampled as a word.
    pub fn number(&self, name: &str) -> Result<Option<f64>, String> {
        match self.get(name) {
            None => Ok(None),
            Some(Value::Number(x)) => Ok(Some(*x)),
            Some(Value::Text(t)) => {
                Err(format!("parameter `{name}` must be a number, got \"{t}\""))
            }
        }
    }
}

/// Draws sample `index` of a (validated) spec with the given sweep seed.
pub fn draw(spec: &SweepSpec, sweep_seed: u64, index: u64) -> Sample {
    let sample_seed = seed::sample_seed(sweep_seed, index);
    let values = spec
        .parameters
        .iter()
        .map(|(name, dist)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed::parameter_seed(sample_seed, name));
            (name.clone(), draw_one(dist, &mut rng))
        })
        .collect();
    Sample {
        index,
        simulation_seed: seed::simulation_seed(sample_seed),
        values,
    }
}

fn draw_one(dist: &Distribution, rng: &mut ChaCha8Rng) -> Value {
    // The spec was validated, so the constructors below cannot fail; the fallbacks only keep
    // this free of panics.
    match dist {
        Distribution::Constant { value } => value.clone(),
        Distribution::Uniform { low, high } => match Uniform::new(*low, *high) {
            Ok(u) => Value::Number(u.sample(rng)),
            Err(_) => Value::Number(*low),
        },
        Distribution::Normal {
            mean,
            std,
            min,
            max,
        } => {
            let Ok(n) = Normal::new(*mean, *std) else {
                return Value::Number(*mean);
            };
            let lo = min.unwrap_or(f64::NEG_INFINITY);
            let hi = max.unwrap_or(f64::INFINITY);
            // Truncation by redrawing; validation guarantees at least ~0.1 % of the mass lies
            // inside, so 100 000 tries fail with probability < e^-100.
            for _ in 0..100_000 {
                let x = n.sample(rng);
                if (lo..=hi).contains(&x) {
                    return Value::Number(x);
                }
            }
            Value::Number(mean.clamp(lo, hi))
        }
        Distribution::LogNormal { mu, sigma } => match LogNormal::new(*mu, *sigma) {
            Ok(d) => Value::Number(d.sample(rng)),
            Err(_) => Value::Number(mu.exp()),
        },
        Distribution::Choice { values, weights } => {
            let i = match weights {
                Some(w) => WeightedIndex::new(w).map(|d| d.sample(rng)).unwrap_or(0),
                None => Uniform::new(0, values.len())
                    .map(|d| d.sample(rng))
                    .unwrap_or(0),
            };
            values[i].clone()
        }
    }
}
