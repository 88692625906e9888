//! Prints the wall cost of one physics step for N hovering UAVs (no processes).
use model::airframe::Airframe;
use std::time::Instant;
use world_proc::physics::{Geometry, Physics, PhysicsParams};

fn main() {
    for n in [1usize, 4, 10, 50, 100] {
        let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
        for i in 0..n {
            p.add_uav(
                Airframe::crazyflie(),
                [(i % 10) as f64 * 1.5, (i / 10) as f64 * 1.5, 1.0],
                0.0,
            );
        }
        let a = Airframe::crazyflie();
        let hover = (a.weight_n(9.80665) / 4.0 / a.max_thrust_per_motor_n) as f32;
        for s in 0..n {
            p.set_command(s, [hover; 4]);
        }
        let steps = 4000;
        let t0 = Instant::now();
        for _ in 0..steps {
            p.step();
        }
        let dt = t0.elapsed().as_secs_f64() / steps as f64;
        println!("N={n:4}: {:.1} us per step", dt * 1e6);
    }
}
