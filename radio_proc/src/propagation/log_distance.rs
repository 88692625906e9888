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
                + 5.0 * p.path_loss_exponent * (distance2_m2 / reference2_m2).log10()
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
        self.received_dbm_memo(
            from,
            to,
            distance2_m2,
            time_s,
            blocked,
            &mut ShadowMemo::default(),
        )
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
        let blocked_db = if blocked {
            self.phy.blocked_loss_db
        } else {
            0.0
        };
        self.phy.tx_power_dbm
            - self.path_loss_at_d2_db(distance2_m2)
            - self.shadowing.loss_db_memo(from, to, time_s, memo)
            - blocked_db
    }

    /// The farthest a frame can arrive, m: beyond it the power is below the sensitivity
    /// whatever the shadowing.
    pub fn max_range_m(&self) -> f64 {
        let p = &self.phy;
        let budget_db = p.tx_power_dbm - p.sensitivity_dbm + MAX_SIGMAS * p.shadowing_sigma_db
            - p.reference_loss_db;
        if budget_db <= 0.0 {
            return p.reference_distance_m;
        }
        p.reference_distance_m * 10f64.powf(budget_db / (10.0 * p.path_loss_exponent))
    }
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
