//! How a frame travels from its sender to a receiver: whether it can reach, and with what
//! chance it is lost on the way. The router asks a [`Propagation`] model at every pick
//! (unicast, broadcast, base station and all UAVs) and sizes its grid by the model's
//! [`Propagation::max_range_m`]; it makes the loss draws itself, in its fixed order, and none
//! for a loss chance of exactly 0 or 1.
//!
//! Each model is a small struct built from the mission's [`RadioParams`]; [`Model`] is the
//! one the mission chose ([`PropagationModel`]), dispatched without a virtual call.
//!
//! [`LogDistance`] answers [`Propagation::reach`] with its range cutoff and the channel's
//! fixed loss only: the router then asks it for each link's power ([`LinkBudget`]) and puts
//! the frame on the air ([`crate::air`]), where the error curve ([`error_rate`]) and the other
//! frames decide.

pub mod error_rate;
mod log_distance;
mod shadowing;

pub use log_distance::{LinkBudget, milliwatts};
pub use shadowing::{MAX_SIGMAS, ShadowMemo, Shadowing};

use model::mission::{PropagationModel, RadioParams};
use model::phy::LogDistanceParams;
use model::radio::Channel;

/// What a model says of one link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// A frame cannot arrive there (counted as lost out of range for a unicast; a broadcast
    /// has no addressee and counts nothing).
    OutOfRange,
    /// A frame can arrive, and is lost with this probability, 0..1.
    Within {
        /// The chance of loss.
        loss: f64,
    },
}

/// A propagation model.
pub trait Propagation {
    /// The link on `channel` from a sender at `from_m` to a receiver at `to_m` (world frame,
    /// m). Where distance matters, a position that is not a number is out of reach.
    fn reach(&self, channel: Channel, from_m: [f64; 3], to_m: [f64; 3]) -> Reach;

    /// The farthest a frame on `channel` can arrive, m (infinite when distance does not
    /// matter): no receiver beyond it is [`Reach::Within`].
    fn max_range_m(&self, channel: Channel) -> f64;
}

/// Today's model (the paper's): a disk of `short_range_m` on the short-range channel, any
/// distance on the long-range one, and each channel's fixed loss chance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Radius of the short-range disk, m.
    pub short_range_m: f64,
    /// Chance that a short-range delivery is lost, 0..1.
    pub short_loss: f64,
    /// Chance that a long-range delivery is lost, 0..1.
    pub long_loss: f64,
}

impl Disk {
    /// The disk of a mission's radio settings.
    pub fn new(params: &RadioParams) -> Self {
        Self {
            short_range_m: params.short_range_m,
            short_loss: params.short_loss,
            long_loss: params.long_loss,
        }
    }
}

impl Propagation for Disk {
    fn reach(&self, channel: Channel, from_m: [f64; 3], to_m: [f64; 3]) -> Reach {
        match channel {
            Channel::ShortRange => {
                // Squared distances: no square root per pair. A NaN is not within.
                let range2_m2 = self.short_range_m * self.short_range_m;
                if distance2_m2(from_m, to_m) <= range2_m2 {
                    Reach::Within {
                        loss: self.short_loss,
                    }
                } else {
                    Reach::OutOfRange
                }
            }
            Channel::LongRange => Reach::Within {
                loss: self.long_loss,
            },
        }
    }

    fn max_range_m(&self, channel: Channel) -> f64 {
        match channel {
            Channel::ShortRange => self.short_range_m,
            Channel::LongRange => f64::INFINITY,
        }
    }
}

/// Log-distance path loss, shadowing, sensitivity: each channel's [`LinkBudget`], reaching as
/// far as its range cutoff, and each channel's fixed loss chance on top.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogDistance {
    /// The settings.
    pub params: LogDistanceParams,
    /// The short-range channel's budget.
    pub short: LinkBudget,
    /// The long-range channel's budget.
    pub long: LinkBudget,
    /// Each channel's range cutoff, m (short, long).
    range_m: [f64; 2],
    /// Each channel's fixed loss chance (short, long).
    loss: [f64; 2],
}

impl LogDistance {
    /// The model of `params`, shadowed from the mission `seed`, with the fixed losses of
    /// `radio`.
    pub fn new(params: LogDistanceParams, seed: u64, radio: &RadioParams) -> Self {
        let short = LinkBudget::new(params.short, seed, 0);
        let long = LinkBudget::new(params.long, seed, 1);
        Self {
            params,
            range_m: [short.max_range_m(), long.max_range_m()],
            short,
            long,
            loss: [radio.short_loss, radio.long_loss],
        }
    }

    /// The budget of `channel`.
    pub fn budget(&self, channel: Channel) -> &LinkBudget {
        match channel {
            Channel::ShortRange => &self.short,
            Channel::LongRange => &self.long,
        }
    }
}

/// Index of a channel in per-channel pairs.
pub fn channel_index(channel: Channel) -> usize {
    match channel {
        Channel::ShortRange => 0,
        Channel::LongRange => 1,
    }
}

impl Propagation for LogDistance {
    fn reach(&self, channel: Channel, from_m: [f64; 3], to_m: [f64; 3]) -> Reach {
        let c = channel_index(channel);
        let range_m = self.range_m[c];
        if distance2_m2(from_m, to_m) <= range_m * range_m {
            Reach::Within { loss: self.loss[c] }
        } else {
            Reach::OutOfRange
        }
    }

    fn max_range_m(&self, channel: Channel) -> f64 {
        self.range_m[channel_index(channel)]
    }
}

/// The model a mission chose.
// One per router, asked at every pick: inline, not behind a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// [`Disk`].
    Disk(Disk),
    /// [`LogDistance`].
    LogDistance(LogDistance),
}

impl Model {
    /// The model of a mission's radio settings, shadowed (where it shadows) from `seed`.
    pub fn new(params: &RadioParams, seed: u64) -> Self {
        match params.propagation {
            PropagationModel::Disk => Self::Disk(Disk::new(params)),
            PropagationModel::LogDistance(phy) => {
                Self::LogDistance(LogDistance::new(phy, seed, params))
            }
        }
    }

    /// The physical layer, under `logDistance`.
    pub fn log_distance(&self) -> Option<&LogDistance> {
        match self {
            Self::Disk(_) => None,
            Self::LogDistance(model) => Some(model),
        }
    }
}

impl Propagation for Model {
    #[inline]
    fn reach(&self, channel: Channel, from_m: [f64; 3], to_m: [f64; 3]) -> Reach {
        match self {
            Self::Disk(disk) => disk.reach(channel, from_m, to_m),
            Self::LogDistance(model) => model.reach(channel, from_m, to_m),
        }
    }

    fn max_range_m(&self, channel: Channel) -> f64 {
        match self {
            Self::Disk(disk) => disk.max_range_m(channel),
            Self::LogDistance(model) => model.max_range_m(channel),
        }
    }
}

/// Squared distance, m².
pub fn distance2_m2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk() -> Disk {
        Disk {
            short_range_m: 10.0,
            short_loss: 0.25,
            long_loss: 0.5,
        }
    }

    #[test]
    fn the_disk_reaches_within_its_range_on_the_short_channel_only() {
        let d = disk();
        let at = |x: f64| [x, 0.0, 0.0];
        let within = Reach::Within { loss: 0.25 };
        assert_eq!(d.reach(Channel::ShortRange, at(0.0), at(0.0)), within);
        // The edge is within; a hair beyond is not; 3D distance.
        assert_eq!(d.reach(Channel::ShortRange, at(0.0), at(10.0)), within);
        assert_eq!(
            d.reach(Channel::ShortRange, at(0.0), at(10.000_001)),
            Reach::OutOfRange
        );
        assert_eq!(
            d.reach(Channel::ShortRange, [0.0; 3], [6.0, 6.0, 6.0]),
            Reach::OutOfRange
        );
        assert_eq!(
            d.reach(Channel::ShortRange, [0.0; 3], [5.0, 5.0, 5.0]),
            within
        );
        // Unknown positions reach nothing.
        let nan = [f64::NAN, 0.0, 0.0];
        assert_eq!(
            d.reach(Channel::ShortRange, nan, at(0.0)),
            Reach::OutOfRange
        );
        assert_eq!(
            d.reach(Channel::ShortRange, at(0.0), nan),
            Reach::OutOfRange
        );
        // The long range reaches any distance, with its own loss.
        assert_eq!(
            d.reach(Channel::LongRange, at(0.0), at(1e9)),
            Reach::Within { loss: 0.5 }
        );
        assert_eq!(d.max_range_m(Channel::ShortRange), 10.0);
        assert_eq!(d.max_range_m(Channel::LongRange), f64::INFINITY);
    }

    #[test]
    fn a_mission_without_a_choice_gets_the_disk_of_its_settings() {
        let params = RadioParams {
            short_range_m: 42.0,
            short_loss: 0.1,
            long_loss: 0.2,
            ..RadioParams::default()
        };
        assert_eq!(
            Model::new(&params, 1),
            Model::Disk(Disk {
                short_range_m: 42.0,
                short_loss: 0.1,
                long_loss: 0.2,
            })
        );
    }
}
