//! A PID loop with integral and output limits, derivative on the measurement.

/// Gains and limits of one PID loop. Units depend on the loop; see where it is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidParams {
    /// Proportional gain (output per unit error).
    pub kp: f64,
    /// Integral gain (output per unit error per second).
    pub ki: f64,
    /// Derivative gain (output per unit error rate), applied to the measurement so that a
    /// setpoint step does not kick.
    pub kd: f64,
    /// The integral term never exceeds ± this (in output units).
    pub integral_limit: f64,
    /// The output is clamped to ± this.
    pub output_limit: f64,
}

impl Default for PidParams {
    /// A pure unit P loop without limits.
    fn default() -> Self {
        Self {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            integral_limit: f64::INFINITY,
            output_limit: f64::INFINITY,
        }
    }
}

/// The terms of the last update, for logging.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PidTerms {
    /// Proportional term.
    pub p: f64,
    /// Integral term.
    pub i: f64,
    /// Derivative term.
    pub d: f64,
    /// Clamped sum.
    pub output: f64,
}

/// One PID loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    /// Gains and limits.
    pub params: PidParams,
    integral: f64,
    last_measured: Option<f64>,
    terms: PidTerms,
}

impl Pid {
    /// A loop with `params`, at rest.
    pub fn new(params: PidParams) -> Self {
        Self {
            params,
            integral: 0.0,
            last_measured: None,
            terms: PidTerms::default(),
        }
    }

    /// One step: the output for `measured` against `setpoint` after `dt_s` seconds.
    pub fn update(&mut self, measured: f64, setpoint: f64, dt_s: f64) -> f64 {
        let p = &self.params;
        let error = setpoint - measured;
        let derivative = match self.last_measured {
            Some(last) if dt_s > 0.0 => -(measured - last) / dt_s,
            _ => 0.0,
        };
        self.last_measured = Some(measured);
        let unclamped = p.kp * error + self.integral + p.kd * derivative;
        // Anti-windup: integrate only while the output is not pushed further into its limit.
        let saturated_high = unclamped >= p.output_limit && error > 0.0;
        let saturated_low = unclamped <= -p.output_limit && error < 0.0;
        if !(saturated_high || saturated_low) {
            self.integral =
                (self.integral + p.ki * error * dt_s).clamp(-p.integral_limit, p.integral_limit);
        }
        let output = (p.kp * error + self.integral + p.kd * derivative)
            .clamp(-p.output_limit, p.output_limit);
        self.terms = PidTerms {
            p: p.kp * error,
            i: self.integral,
            d: p.kd * derivative,
            output,
        };
        output
    }

    /// Forgets the integral and the last measurement.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.last_measured = None;
        self.terms = PidTerms::default();
    }

    /// The terms of the last update.
    pub fn terms(&self) -> PidTerms {
        self.terms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_only() {
        let mut pid = Pid::new(PidParams {
            kp: 2.0,
            ..Default::default()
        });
        assert_eq!(pid.update(1.0, 3.0, 0.01), 4.0);
        assert_eq!(pid.terms().p, 4.0);
    }

    #[test]
    fn output_is_limited() {
        let mut pid = Pid::new(PidParams {
            kp: 100.0,
            output_limit: 5.0,
            ..Default::default()
        });
        assert_eq!(pid.update(0.0, 1.0, 0.01), 5.0);
        assert_eq!(pid.update(0.0, -1.0, 0.01), -5.0);
    }

    #[test]
    fn integral_is_limited_and_reset() {
        let mut pid = Pid::new(PidParams {
            kp: 0.0,
            ki: 10.0,
            integral_limit: 0.5,
            ..Default::default()
        });
        for _ in 0..1000 {
            pid.update(0.0, 1.0, 0.01);
        }
        assert_eq!(pid.terms().i, 0.5);
        pid.reset();
        assert_eq!(pid.terms().i, 0.0);
        assert_eq!(pid.update(0.0, 1.0, 0.01), 0.1);
    }

    #[test]
    fn no_windup_while_saturated() {
        let mut pid = Pid::new(PidParams {
            kp: 1.0,
            ki: 1.0,
            output_limit: 1.0,
            ..Default::default()
        });
        for _ in 0..1000 {
            pid.update(0.0, 10.0, 0.01);
        }
        assert_eq!(pid.terms().i, 0.0);
    }

    #[test]
    fn derivative_acts_on_measurement_not_setpoint() {
        let mut pid = Pid::new(PidParams {
            kp: 0.0,
            kd: 1.0,
            ..Default::default()
        });
        pid.update(0.0, 0.0, 0.1);
        assert_eq!(pid.update(0.0, 5.0, 0.1), 0.0); // setpoint step: no kick
        assert!((pid.update(1.0, 5.0, 0.1) + 10.0).abs() < 1e-12); // measurement rises: damping
    }
}
