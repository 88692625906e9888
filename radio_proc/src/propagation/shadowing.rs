//! Log-normal shadowing that changes with time, seeded, without per-link state: each link
//! (the pair of agents, either way round, and the channel) has an independent standard normal
//! value per time bucket of the coherence time, drawn from a stream named by the link and the
//! bucket; between two buckets' values it is interpolated and scaled back to unit variance,
//!
//!   X(t) = σ·((1 − u)·g_k + u·g_{k+1}) / √((1 − u)² + u²),   k = ⌊t/T⌋, u = t/T − k,
//!
//! so that X(t) is N(0, σ²) at every t, continuous, and independent of itself two coherence
//! times apart; at lag T its correlation, averaged over t, is ∫₀¹ u(1 − u)/((1 − u)² + u²) du
//! ≈ 0.285 (the test checks both). Clamped to ±4σ, so that a link's reach has a bound.

use model::rng::Rng;

/// How many standard deviations shadowing may reach either way.
pub const MAX_SIGMAS: f64 = 4.0;

/// Stream ids of shadowing values: 2^43 and above, apart from the agents', the radio's and
/// the world's streams.
const STREAM_BASE: u64 = 1 << 43;

/// Most entries of a memo: a direct-mapped table of up to 2^20 links (32 MiB), each slot
/// holding the last link hashed there; sized for the links a swarm has (its agents' pairs).
const MAX_MEMO_SLOTS: usize = 1 << 20;

/// One memo entry: the link, its bucket, and the bucket's and the next one's normal values.
#[derive(Debug, Clone, Copy)]
struct MemoEntry {
    pair: u64,
    bucket: u64,
    g0: f64,
    g1: f64,
}

/// The current buckets' normal values of the links asked about: a link asked every tick
/// draws its values once a coherence time rather than twice a tick. A memo only: a link
/// whose entry another took draws its values again, the same ones.
#[derive(Debug, Default, Clone)]
pub struct ShadowMemo {
    entries: Vec<MemoEntry>,
    /// Slots it takes when first used.
    slots: usize,
}

impl ShadowMemo {
    /// A memo for the links among `agents` agents: a slot for each pair, rounded up to a power
    /// of two (1024 at least, [`MAX_MEMO_SLOTS`] at most), taken when it is first used.
    pub fn for_agents(agents: usize) -> Self {
        let pairs = agents.saturating_mul(agents.saturating_sub(1)) / 2;
        Self {
            entries: Vec::new(),
            slots: pairs.next_power_of_two().clamp(1 << 10, MAX_MEMO_SLOTS),
        }
    }

    /// The entry of `pair` in `bucket`, if the memo holds it, and where it goes.
    fn slot(&mut self, pair: u64) -> &mut MemoEntry {
        if self.entries.is_empty() {
            let empty = MemoEntry {
                pair: u64::MAX,
                bucket: u64::MAX,
                g0: 0.0,
                g1: 0.0,
            };
            let slots = if self.slots == 0 { 1 << 10 } else { self.slots };
            self.entries = vec![empty; slots];
        }
        // The high bits of a multiplicative hash, as many as the table (a power of two) takes.
        let hash = pair.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let index = (hash >> (64 - self.entries.len().trailing_zeros().max(1))) as usize
            & (self.entries.len() - 1);
        &mut self.entries[index]
    }
}

/// A link's shadowing on one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shadowing {
    /// The mission seed.
    pub seed: u64,
    /// Standard deviation, dB.
    pub sigma_db: f64,
    /// Coherence time, s.
    pub coherence_s: f64,
    /// 0 or 1: which channel, so that the two do not fade together.
    pub channel: u64,
}

impl Shadowing {
    /// The shadowing of the link between agents `a` and `b` at `time_s`, dB (positive: more
    /// loss).
    pub fn loss_db(&self, a: u32, b: u32, time_s: f64) -> f64 {
        if self.sigma_db == 0.0 {
            return 0.0;
        }
        let mut memo = ShadowMemo {
            entries: vec![
                MemoEntry {
                    pair: u64::MAX,
                    bucket: u64::MAX,
                    g0: 0.0,
                    g1: 0.0,
                };
                1
            ],
            slots: 1,
        };
        self.loss_db_memo(a, b, time_s, &mut memo)
    }

    /// [`Self::loss_db`], with the link's two normal values of its current buckets kept in
    /// `memo` (a memo only: the same value either way, drawn again when the bucket moves on).
    pub fn loss_db_memo(&self, a: u32, b: u32, time_s: f64, memo: &mut ShadowMemo) -> f64 {
        if self.sigma_db == 0.0 {
            return 0.0;
        }
        let position = (time_s / self.coherence_s).max(0.0);
        let bucket = position.floor();
        let u = position - bucket;
        let bucket = bucket as u64;
        let (low, high) = if a <= b { (a, b) } else { (b, a) };
        let pair = (u64::from(low) << 32) | u64::from(high);
        let entry = memo.slot(pair);
        if entry.pair != pair || entry.bucket != bucket {
            *entry = MemoEntry {
                pair,
                bucket,
                g0: self.standard_normal(pair, bucket),
                g1: self.standard_normal(pair, bucket.saturating_add(1)),
            };
        }
        let (g0, g1) = (entry.g0, entry.g1);
        let w0 = 1.0 - u;
        let x = (w0 * g0 + u * g1) / (w0 * w0 + u * u).sqrt();
        self.sigma_db * x.clamp(-MAX_SIGMAS, MAX_SIGMAS)
    }

    /// The standard normal value of the link `pair` (its lower id in the high half) in time
    /// bucket `bucket`.
    fn standard_normal(&self, pair: u64, bucket: u64) -> f64 {
        // Every (pair, channel, bucket) its own stream: the seed mixed with the pair first,
        // then a stream id from the bucket and channel.
        let seed = self.seed ^ pair.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let stream =
            STREAM_BASE | (bucket.wrapping_mul(2).wrapping_add(self.channel) & (STREAM_BASE - 1));
        Rng::for_stream(seed, stream).normal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shadowing() -> Shadowing {
        Shadowing {
            seed: 7,
            sigma_db: 4.0,
            coherence_s: 1.0,
            channel: 0,
        }
    }

    #[test]
    fn it_is_the_same_both_ways_and_on_every_call() {
        let s = shadowing();
        for t in [0.0, 0.3, 1.7, 99.25] {
            assert_eq!(s.loss_db(3, 9, t), s.loss_db(9, 3, t));
            assert_eq!(s.loss_db(3, 9, t).to_bits(), s.loss_db(3, 9, t).to_bits());
        }
        let other = Shadowing { channel: 1, ..s };
        assert_ne!(s.loss_db(3, 9, 0.5), other.loss_db(3, 9, 0.5));
        assert_eq!(Shadowing { sigma_db: 0.0, ..s }.loss_db(3, 9, 0.5), 0.0);
    }

    /// Mean, standard deviation and the correlation at `lag_s` over many links and times.
    fn statistics(lag_s: f64) -> (f64, f64, f64) {
        let s = shadowing();
        let (mut sum, mut sum2, mut cross) = (0.0, 0.0, 0.0);
        let mut n = 0.0;
        for link in 0..4000u32 {
            // A time per link, spread over the buckets' phases.
            let t = f64::from(link % 1000) * 0.0137 + 3.0;
            let x = s.loss_db(link, link + 10_000, t) / s.sigma_db;
            let y = s.loss_db(link, link + 10_000, t + lag_s) / s.sigma_db;
            sum += x;
            sum2 += x * x;
            cross += x * y;
            n += 1.0;
        }
        let mean = sum / n;
        (mean, (sum2 / n - mean * mean).sqrt(), cross / n)
    }

    #[test]
    fn it_has_its_mean_sigma_and_correlation_in_time() {
        let (mean, sigma, _) = statistics(0.0);
        // 4000 samples: the mean's standard error is 0.016, the sigma's 0.011.
        assert!(mean.abs() < 0.06, "mean {mean}");
        assert!((sigma - 1.0).abs() < 0.05, "sigma {sigma}");
        // Two coherence times apart: independent.
        let (_, _, far) = statistics(2.0);
        assert!(far.abs() < 0.06, "{far}");
        // One coherence time apart: the integral in the module's text.
        let mut expected = 0.0;
        let steps = 100_000;
        for i in 0..steps {
            let u = (f64::from(i) + 0.5) / f64::from(steps);
            expected += u * (1.0 - u) / ((1.0 - u).powi(2) + u * u) / f64::from(steps);
        }
        assert!((expected - 0.285).abs() < 0.002, "{expected}");
        let (_, _, one) = statistics(1.0);
        assert!((one - expected).abs() < 0.06, "{one} against {expected}");
        // A tenth of it: nearly the same value.
        let (_, _, near) = statistics(0.1);
        assert!(near > 0.85, "{near}");
    }

    #[test]
    fn the_memo_gives_the_same_values() {
        let s = shadowing();
        let mut memo = ShadowMemo::default();
        for step in 0..3000u32 {
            let t = f64::from(step) * 0.0025;
            for (a, b) in [(1, 2), (2, 1), (7, 3)] {
                assert_eq!(s.loss_db(a, b, t), s.loss_db_memo(a, b, t, &mut memo));
            }
        }
    }

    #[test]
    fn it_never_passes_four_sigmas() {
        let s = shadowing();
        for link in 0..20_000u32 {
            let x = s.loss_db(link, 1, f64::from(link) * 0.01);
            assert!(x.abs() <= MAX_SIGMAS * s.sigma_db);
        }
    }
}
