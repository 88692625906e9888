//! The seeded random number generator of the simulation path.
//!
//! Every agent and the radio draw from their own stream, derived from the mission seed and
//! their id, so that results depend only on the seed. The generator is xoshiro256++ seeded
//! through SplitMix64, written out here so that a stream never changes with a dependency's
//! version.

mod ziggurat;

/// A seeded xoshiro256++ generator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    state: [u64; 4],
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Stream ids that are not agent ids.
pub mod stream {
    /// The radio's loss draws.
    pub const RADIO: u64 = 1 << 40;
    /// The world's fault draws.
    pub const WORLD: u64 = (1 << 40) + 1;

    /// The turbulence met by the UAV with id `agent_id`, in the world (2^41 + id: above
    /// every agent id, which is a `u32`, and apart from [`RADIO`] and [`WORLD`]).
    pub const fn wind(agent_id: u32) -> u64 {
        (1 << 41) + agent_id as u64
    }

    /// The sensor noise of the agent with id `agent_id`, in its process (2^42 + id), apart
    /// from its behaviour's stream (its id).
    pub const fn sensors(agent_id: u32) -> u64 {
        (1 << 42) + agent_id as u64
    }
}

impl Rng {
    /// The stream `stream` of the mission seed `seed` (an agent uses its id).
    pub fn for_stream(seed: u64, stream: u64) -> Self {
        let mut x = seed ^ splitmix64(&mut stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let state = [
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
        ];
        Self { state }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [low, high).
    pub fn uniform_in(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.uniform()
    }

    /// True with probability `p` (clamped to 0..1).
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p.clamp(0.0, 1.0)
    }

    /// Standard normal, by the ziggurat method: the draw of sensor noise and turbulence.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        ziggurat::standard_normal(self)
    }

    /// Standard normal by Box–Muller: the stream of Python behaviours' `gauss`, which keeps
    /// the values it had before the ziggurat (the results of their missions without sensors
    /// or turbulence stay as they were).
    pub fn normal_box_muller(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1], so ln is finite
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_streams_differ() {
        let mut a = Rng::for_stream(7, 1);
        let mut b = Rng::for_stream(7, 1);
        let mut c = Rng::for_stream(7, 2);
        let mut d = Rng::for_stream(8, 1);
        let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        assert_eq!(xs, (0..8).map(|_| b.next_u64()).collect::<Vec<_>>());
        assert_ne!(xs, (0..8).map(|_| c.next_u64()).collect::<Vec<_>>());
        assert_ne!(xs, (0..8).map(|_| d.next_u64()).collect::<Vec<_>>());
    }

    #[test]
    fn uniform_mean_and_normal_moments() {
        let mut r = Rng::for_stream(1, 0);
        let n = 100_000;
        let mean = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let xs: Vec<f64> = (0..n).map(|_| r.normal_box_muller()).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n as f64;
        assert!(m.abs() < 0.02 && (var - 1.0).abs() < 0.03, "{m} {var}");
    }
}
