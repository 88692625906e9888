//! The faults part of the world: what the mission injects into each UAV (its scheduled
//! faults, and the flight time at which each random kind strikes it), the world's random
//! stream that chooses them, and the record of what was injected. It decides what strikes and
//! when; the world carries a strike out (a motor fails, the battery drains, the process dies).

use crate::results::FaultRecord;
use model::mission::{FaultKind, FaultRates, Mission, ScheduledFault};
use model::rng::Rng;
use model::{TICK_S, sim_time_s, ticks_in};

/// One UAV's faults.
#[derive(Debug, Clone, Default)]
struct UavFaults {
    scheduled: Vec<ScheduledFault>,
    /// Flight time at which each random fault kind strikes (infinite for a zero rate, or
    /// once it struck), s.
    random_at_s: [f64; 3],
    /// Time alive and off the ground, s.
    flight_s: f64,
    /// What was injected, in order.
    injected: Vec<FaultRecord>,
}

/// A fault due now, as [`Faults::strike`] records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Strike {
    /// What fails.
    pub(super) kind: FaultKind,
    /// For a propeller: the motor (0..3).
    pub(super) motor: Option<u8>,
    /// `scheduled` (the mission file) or `random` (a rate).
    pub(super) origin: &'static str,
}

/// Which faults of a UAV are due at a tick (see [`Faults::due_at`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Due {
    /// One of its scheduled faults, as the mission names it.
    Scheduled(FaultKind, Option<u8>),
    /// A random kind whose flight time has come.
    Random(FaultKind),
}

/// The faults of every UAV ([module docs](self)).
#[derive(Debug)]
pub(super) struct Faults {
    /// The world's stream: the random fault times, then the motors of propeller faults.
    rng: Rng,
    uavs: Vec<UavFaults>,
}

impl Faults {
    /// The faults of `mission`'s UAVs.
    pub(super) fn of_mission(mission: &Mission) -> Self {
        let plans = mission
            .agents
            .iter()
            .map(|a| (a.scheduled_faults.clone(), a.fault_rates));
        Self::new(mission.seed, plans)
    }

    /// The faults of UAVs with these scheduled faults and rates, by slot: the random fault
    /// times drawn from the world's stream of `seed`, one draw per kind and UAV in slot order,
    /// always.
    fn new(seed: u64, plans: impl Iterator<Item = (Vec<ScheduledFault>, FaultRates)>) -> Self {
        let mut rng = Rng::for_stream(seed, model::rng::stream::WORLD);
        let uavs = plans
            .map(|(scheduled, rates)| UavFaults {
                scheduled,
                random_at_s: random_fault_times_s(&rates, &mut rng),
                flight_s: 0.0,
                injected: Vec::new(),
            })
            .collect();
        Self { rng, uavs }
    }

    /// The UAV in `slot` flew the tick just stepped (alive, off the ground).
    pub(super) fn flew_a_tick(&mut self, slot: usize) {
        if let Some(uav) = self.uavs.get_mut(slot) {
            uav.flight_s += TICK_S;
        }
    }

    /// What is due for the UAV in `slot` at `tick`: its scheduled faults of the tick, in the
    /// mission's order, then the random kinds whose flight time has come. The world strikes
    /// them in order while the UAV lives ([`Faults::strike`]); a random kind strikes once.
    pub(super) fn due_at(&self, slot: usize, tick: u64) -> Vec<Due> {
        let Some(uav) = self.uavs.get(slot) else {
            return Vec::new();
        };
        let scheduled = uav
            .scheduled
            .iter()
            .filter(|f| ticks_in(f.at_s) == tick)
            .map(|f| Due::Scheduled(f.kind, f.motor));
        let random = FaultKind::ALL
            .iter()
            .enumerate()
            .filter(|(k, _)| uav.flight_s >= uav.random_at_s[*k])
            .map(|(_, kind)| Due::Random(*kind));
        scheduled.chain(random).collect()
    }

    /// Strikes `due` at the UAV in `slot` at `tick`: a propeller fault without a motor gets one
    /// from the world's stream; the fault is recorded, and a random kind will not strike
    /// again.
    pub(super) fn strike(&mut self, slot: usize, due: Due, tick: u64) -> Strike {
        let (kind, motor, origin) = match due {
            Due::Scheduled(kind, motor) => (kind, motor, "scheduled"),
            Due::Random(kind) => {
                if let (Some(uav), Some(k)) = (
                    self.uavs.get_mut(slot),
                    FaultKind::ALL.iter().position(|k| *k == kind),
                ) {
                    uav.random_at_s[k] = f64::INFINITY;
                }
                (kind, None, "random")
            }
        };
        let motor = match kind {
            FaultKind::Propeller => Some(motor.unwrap_or((self.rng.next_u64() % 4) as u8)),
            _ => None,
        };
        if let Some(uav) = self.uavs.get_mut(slot) {
            uav.injected.push(FaultRecord {
                kind,
                tick,
                time_s: sim_time_s(tick),
                motor,
                origin,
            });
        }
        Strike {
            kind,
            motor,
            origin,
        }
    }

    /// The faults injected into `slot` so far, in order.
    pub(super) fn injected(&self, slot: usize) -> &[FaultRecord] {
        self.uavs.get(slot).map_or(&[], |u| u.injected.as_slice())
    }
}

/// The flight time at which each random fault kind strikes a UAV with `rates` (infinite for
/// a zero rate), s: one draw per kind, always.
fn random_fault_times_s(rates: &FaultRates, rng: &mut Rng) -> [f64; 3] {
    let mut random_at_s = [f64::INFINITY; 3];
    for (k, kind) in FaultKind::ALL.iter().enumerate() {
        let u = rng.uniform();
        let per_s = rates.of(*kind) / 3600.0;
        if per_s > 0.0 {
            random_at_s[k] = -(1.0 - u).ln() / per_s;
        }
    }
    random_at_s
}

#[cfg(test)]
mod tests {
    use super::*;

    const NONE: FaultRates = FaultRates {
        propeller_per_h: 0.0,
        battery_per_h: 0.0,
        software_per_h: 0.0,
    };

    fn at(kind: FaultKind, at_s: f64, motor: Option<u8>) -> ScheduledFault {
        ScheduledFault { kind, at_s, motor }
    }

    #[test]
    fn scheduled_faults_are_due_at_their_tick_in_the_missions_order() {
        let plan = vec![
            at(FaultKind::Battery, 1.0, None),
            at(FaultKind::Propeller, 1.0, Some(2)),
            at(FaultKind::Software, 2.0, None),
        ];
        let mut faults = Faults::new(7, [(plan, NONE)].into_iter());
        assert_eq!(faults.due_at(0, 399), vec![]);
        let due = faults.due_at(0, 400);
        assert_eq!(
            due,
            vec![
                Due::Scheduled(FaultKind::Battery, None),
                Due::Scheduled(FaultKind::Propeller, Some(2))
            ]
        );
        let strikes: Vec<Strike> = due.into_iter().map(|d| faults.strike(0, d, 400)).collect();
        assert_eq!(strikes[1].motor, Some(2), "the mission's motor");
        assert_eq!(strikes[0].motor, None);
        assert_eq!(faults.injected(0).len(), 2);
        assert_eq!(faults.injected(0)[1].origin, "scheduled");
        assert_eq!(
            faults.due_at(0, 800),
            vec![Due::Scheduled(FaultKind::Software, None)]
        );
        assert_eq!(faults.due_at(1, 400), vec![], "no such UAV");
    }

    #[test]
    fn a_random_fault_strikes_once_after_its_flight_time_and_draws_its_motor_from_the_seed() {
        // A propeller failure an hour: due within hours of flight, at a time the seed fixes.
        let rates = FaultRates {
            propeller_per_h: 1.0,
            ..NONE
        };
        let fly_until_due = |seed| {
            let mut faults = Faults::new(seed, [(Vec::new(), rates)].into_iter());
            let mut ticks = 0u64;
            while faults.due_at(0, ticks).is_empty() {
                faults.flew_a_tick(0);
                ticks += 1;
                assert!(ticks < 400 * 3600 * 100, "never due");
            }
            let strike = faults.strike(0, Due::Random(FaultKind::Propeller), ticks);
            assert_eq!(faults.due_at(0, ticks + 1), vec![], "once");
            assert_eq!(faults.injected(0)[0].origin, "random");
            (ticks, strike.motor)
        };
        let (ticks, motor) = fly_until_due(3);
        assert!(motor.is_some_and(|m| m < 4), "{motor:?}");
        assert_eq!(
            fly_until_due(3),
            (ticks, motor),
            "the same seed, the same fault"
        );
        assert_ne!(fly_until_due(4).0, ticks, "another seed, another time");
    }
}
