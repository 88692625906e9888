//! The `logDistance` model's link budget on one channel: received power from the transmit
//! power, the log-distance path loss (ns-3's `LogDistancePropagationLossModel`),
//!
//!   L(d) = L0 + 10·n·log10(d/d0) for d > d0, and L0 closer,
//!
//! the link's [`Shadowing`] and, when the line of sight is blocked, the channel's blocked
//! loss; and the farthest a frame can arrive: where the unshadowed power, raised by the
//! largest shadowing, falls to the sensitivity.

use super::shadowing::{MAX_SIGMAS, ShadowMemo, Shadowing};
use model::phy::ChannelPhy;

/// One channel's link budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBudget {
    /// The channel's settings.
    pub phy: ChannelPhy,
    /// Its shadowing.
    pub shadowing: Shadowing,
}

impl LinkBudget {
    /// The budget of `phy`, shadowed from the mission `seed` (`channel` 0 or 1).
    pub fn new(phy: ChannelPhy, seed: u64, channel: u64) -> Self {
        Self {
            phy,
            shadowing: Shadowing {
                seed,
                sigma_db: phy.shadowing_sigma_db,
                coherence_s: phy.shadowing_coherence_s,
                channel,
            },
        }
    }

    /// Path loss at `distance_m`, dB.
    pub fn path_loss_db(&self, distance_m: f64) -> f64 {
        self.path_loss_at_d2_db(distance_m * distance_m)
    }

    /// Path loss at the squared distance `distance2_m2`, dB: 10·n·log10(d/d0) as
    /// 5·n·log10(d²/d0²), no square root.
    fn path_loss_at_d2_db(&self, distance2_m2: f64) -> f64 {
        let p = &self.phy;
        let reference2_m2 = p.reference_distance_m * p.reference_distance_m;
        if distance2_m2 <= reference2_m2 {
            p.reference_loss_db
        } else {
            p.reference_loss_db
                + 5.0 * p.path_loss_exponent * log10_of(distance2_m2 / reference2_m2)
        }
    }

    /// Power received from agent `from` by agent `to` at the squared distance
    /// `distance2_m2` at `time_s`, dBm, `blocked` when their line of sight is.
    pub fn received_dbm(
        &self,
        from: u32,
        to: u32,
        distance2_m2: f64,
        time_s: f64,
        blocked: bool,
    ) -> f64 {
        let shadowing_db = self.shadowing.loss_db(from, to, time_s);
        self.received_with_dbm(distance2_m2, shadowing_db, blocked)
    }

    /// [`Self::received_dbm`] with the shadowing's values kept in `memo`.
    pub fn received_dbm_memo(
        &self,
        from: u32,
        to: u32,
        distance2_m2: f64,
        time_s: f64,
        blocked: bool,
        memo: &mut ShadowMemo,
    ) -> f64 {
        let shadowing_db = self.shadowing.loss_db_memo(from, to, time_s, memo);
        self.received_with_dbm(distance2_m2, shadowing_db, blocked)
    }

    /// The transmit power less the path loss at `distance2_m2`, the shadowing and, when
    /// `blocked`, the blocked loss, dBm.
    fn received_with_dbm(&self, distance2_m2: f64, shadowing_db: f64, blocked: bool) -> f64 {
        let blocked_db = if blocked {
            self.phy.blocked_loss_db
        } else {
            0.0
        };
        self.phy.tx_power_dbm - self.path_loss_at_d2_db(distance2_m2) - shadowing_db - blocked_db
    }

    /// The farthest a frame reaches, m: beyond it the power is below both the sensitivity
    /// and the carrier-sense threshold whatever the shadowing (so that a frame a transmitter
    /// would sense is within reach even where it cannot be received).
    pub fn max_range_m(&self) -> f64 {
        let p = &self.phy;
        let weakest_dbm = p.sensitivity_dbm.min(p.cca_threshold_dbm);
        let budget_db =
            p.tx_power_dbm - weakest_dbm + MAX_SIGMAS * p.shadowing_sigma_db - p.reference_loss_db;
        if budget_db <= 0.0 {
            return p.reference_distance_m;
        }
        p.reference_distance_m * 10f64.powf(budget_db / (10.0 * p.path_loss_exponent))
    }
}

/// log10(x) for x ≥ 1, to about 1e-14: the exponent's bits and the atanh series of the
/// mantissa (ln m = 2·atanh((m − 1)/(m + 1)), m within √½..√2), some five times cheaper
/// than the C library's, which the radio asks for every link of every frame. Anything else
/// goes to the library.
pub fn log10_of(x: f64) -> f64 {
    if !(x.is_finite() && x >= 1.0) {
        return x.log10();
    }
    let bits = x.to_bits();
    let mut exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > core::f64::consts::SQRT_2 {
        m *= 0.5;
        exponent += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    // 2t (1 + t²/3 + t⁴/5 + … + t¹⁴/15): t² ≤ 0.0295, the next term is below 1e-14.
    let series = 1.0
        + t2 * (1.0 / 3.0
            + t2 * (1.0 / 5.0
                + t2 * (1.0 / 7.0
                    + t2 * (1.0 / 9.0
                        + t2 * (1.0 / 11.0 + t2 * (1.0 / 13.0 + t2 * (1.0 / 15.0)))))));
    let ln = exponent as f64 * core::f64::consts::LN_2 + 2.0 * t * series;
    ln * core::f64::consts::LOG10_E
}

/// dBm to mW.
pub fn milliwatts(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget(sigma_db: f64) -> LinkBudget {
        let phy = ChannelPhy {
            shadowing_sigma_db: sigma_db,
            ..ChannelPhy::short_range()
        };
        LinkBudget::new(phy, 1, 0)
    }

    #[test]
    fn the_fast_logarithm_is_the_librarys_to_1e_13() {
        let mut x = 1.0f64;
        while x < 1e12 {
            let (fast, exact) = (log10_of(x), x.log10());
            assert!(
                (fast - exact).abs() <= 1e-13 * exact.abs().max(1.0),
                "{x}: {fast} {exact}"
            );
            x *= 1.000_37;
        }
        for x in [1.0, 2.0, core::f64::consts::SQRT_2, 10.0, 1e300] {
            assert!((log10_of(x) - x.log10()).abs() < 1e-12, "{x}");
        }
        assert!(log10_of(f64::NAN).is_nan());
        assert_eq!(log10_of(0.5), 0.5f64.log10());
    }

    #[test]
    fn the_path_loss_follows_the_log_distance_law() {
        // ns-3's documented defaults: exponent 3, 46.6777 dB at 1 m (Friis at 5.15 GHz).
        let ns3 = LinkBudget::new(
            ChannelPhy {
                reference_loss_db: 46.6777,
                path_loss_exponent: 3.0,
                reference_distance_m: 1.0,
                ..ChannelPhy::short_range()
            },
            1,
            0,
        );
        for (d_m, loss_db) in [
            (0.5, 46.6777),
            (1.0, 46.6777),
            (10.0, 76.6777),
            (100.0, 106.6777),
        ] {
            assert!((ns3.path_loss_db(d_m) - loss_db).abs() < 1e-9, "{d_m} m");
        }
        // Free space from 1 m at 2.4 GHz: 20·log10(4π/λ), λ = c / 2.4 GHz.
        let lambda_m = 299_792_458.0 / 2.4e9;
        let friis_db = 20.0 * (4.0 * core::f64::consts::PI / lambda_m).log10();
        assert!((friis_db - ChannelPhy::short_range().reference_loss_db).abs() < 0.01);
        let free = LinkBudget::new(
            ChannelPhy {
                path_loss_exponent: 2.0,
                ..ChannelPhy::short_range()
            },
            1,
            0,
        );
        let friis_100_db = 20.0 * (4.0 * core::f64::consts::PI * 100.0 / lambda_m).log10();
        assert!((free.path_loss_db(100.0) - friis_100_db).abs() < 0.01);
    }

    #[test]
    fn the_received_power_is_the_budget_less_every_loss() {
        let b = budget(0.0);
        let clear = b.received_dbm(1, 2, 100.0, 0.0, false);
        assert!((clear - (0.0 - 40.05 - 30.0)).abs() < 1e-9, "{clear}");
        let blocked = b.received_dbm(1, 2, 100.0, 0.0, true);
        assert!((clear - blocked - 20.0).abs() < 1e-9);
        let shadowed = budget(4.0);
        let x = shadowed.received_dbm(1, 2, 100.0, 3.3, false);
        assert!((x - clear).abs() <= 16.0 + 1e-9);
        assert_eq!(x, shadowed.received_dbm(2, 1, 100.0, 3.3, false));
    }

    #[test]
    fn nothing_arrives_beyond_the_range() {
        for sigma_db in [0.0, 4.0, 8.0] {
            let b = budget(sigma_db);
            let range_m = b.max_range_m();
            // At the range, the best shadowing gives just the sensitivity.
            let best = b.phy.tx_power_dbm - b.path_loss_db(range_m) + MAX_SIGMAS * sigma_db;
            assert!((best - b.phy.sensitivity_dbm).abs() < 1e-9, "{best}");
            for t in 0..200 {
                let d_m = range_m * 1.0001;
                let p = b.received_dbm(t, t + 1, d_m * d_m, f64::from(t) * 0.1, false);
                assert!(p < b.phy.sensitivity_dbm);
            }
        }
        // No shadowing: 0 dBm, 40.05 dB at 1 m, n = 3, −95 dBm: 10^(54.95/30) m.
        assert!((budget(0.0).max_range_m() - 10f64.powf(54.95 / 30.0)).abs() < 1e-9);
        assert!((milliwatts(-30.0) - 1e-3).abs() < 1e-18);
    }
}
