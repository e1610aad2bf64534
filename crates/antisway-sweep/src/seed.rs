//! Counter-based seed derivation: every random stream of a sweep is a pure function of the
//! spec's seed and a few counters (sample index, parameter name), so results depend neither on
//! the number of threads nor on how the samples are split into shards.

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer whose outputs
/// for consecutive inputs are statistically independent.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Derives the seed of a child stream from a parent seed and a counter.
pub fn derive(parent: u64, counter: u64) -> u64 {
    // Mixing twice keeps (parent, counter) and (parent', counter') with parent ^ counter
    // equal from colliding.
    mix64(mix64(parent) ^ counter)
}

/// A stable 64-bit hash of a name (FNV-1a), used as a counter for per-name streams; unlike
/// std's hasher it never changes between Rust versions.
pub fn name_hash(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

/// The seed of sample `index` of a sweep with seed `sweep_seed`.
pub fn sample_seed(sweep_seed: u64, index: u64) -> u64 {
    derive(sweep_seed, index)
}

/// The seed of the simulator's own random processes (turbulence, sensor noise) for a sample:
/// the same for every controller, so that controllers meet the same gusts and noise.
pub fn simulation_seed(sample_seed: u64) -> u64 {
    derive(sample_seed, name_hash("simulation"))
}

/// The seed of one parameter's draw for a sample. Each parameter has its own stream, so adding
/// a parameter to a spec does not change the values drawn for the others.
pub fn parameter_seed(sample_seed: u64, parameter: &str) -> u64 {
    derive(sample_seed, name_hash(parameter))
}

/// The sweep seed of the held-out set of `antisway optimize`: another stream than the
/// training set's (which uses the spec's seed itself).
pub fn held_out_seed(sweep_seed: u64) -> u64 {
    derive(sweep_seed, name_hash("held-out"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix64_matches_the_published_splitmix_sequence() {
        // SplitMix64 seeded with 1234567: first outputs of the reference generator
        // (state += golden gamma, then the finaliser), as in Vigna's splitmix64.c.
        let mut state: u64 = 1234567;
        let mut next = || {
            let out = mix64(state);
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            out
        };
        assert_eq!(next(), 6457827717110365317);
        assert_eq!(next(), 3203168211198807973);
    }

    #[test]
    fn streams_differ_by_index_and_name() {
        let a = sample_seed(7, 0);
        let b = sample_seed(7, 1);
        assert_ne!(a, b);
        assert_ne!(
            parameter_seed(a, "wind_speed"),
            parameter_seed(a, "payload_mass")
        );
        assert_ne!(simulation_seed(a), simulation_seed(b));
        assert_eq!(sample_seed(7, 5), sample_seed(7, 5));
    }

    #[test]
    fn fnv_hash_is_the_standard_one() {
        assert_eq!(name_hash(""), 0xcbf29ce484222325);
        assert_eq!(name_hash("a"), 0xaf63dc4c8601ec8c);
    }
}
