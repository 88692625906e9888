//! What one physics step costs, without processes or IPC: N Crazyflies on a 2 m grid hold
//! hover thrust 1 m above the ground while rapier steps them.
//!
//!     cargo run --release -p world_proc --example physics_step -- 1 10 100
//!
//! Prints, for each N, the mean wall time of `Physics::step` over 4000 steps (10 s simulated).

use model::airframe::Airframe;
use std::time::Instant;
use world_proc::physics::{Geometry, Physics, PhysicsParams};

const STEPS: usize = 4000;

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1, 10, 100]
    } else {
        sizes
    };
    println!("    N   µs/step   µs/UAV");
    for n in sizes {
        let airframe = Airframe::crazyflie();
        let mut physics = Physics::new(PhysicsParams::default(), &Geometry::default());
        let side = (n as f64).sqrt().ceil() as usize;
        for i in 0..n {
            let (x, y) = ((i % side) as f64 * 2.0, (i / side) as f64 * 2.0);
            physics.add_uav(airframe, [x, y, 1.0], 0.0);
        }
        let hover = (airframe.weight_n(PhysicsParams::default().gravity_m_s2)
            / 4.0
            / airframe.max_thrust_per_motor_n) as f32;
        for slot in 0..n {
            physics.set_command(slot, [hover; 4]);
        }
        // Warm up: the motors spin up and rapier sizes its buffers.
        for _ in 0..400 {
            physics.step();
        }
        let started = Instant::now();
        for _ in 0..STEPS {
            physics.step();
        }
        let per_step_us = started.elapsed().as_secs_f64() * 1e6 / STEPS as f64;
        println!("{n:>5} {per_step_us:>9.2} {:>8.2}", per_step_us / n as f64);
    }
}
