//! The rigid-body world: rapier, ENU (gravity along −z), a ground plane at z = 0, and one
//! dynamic body per UAV whose motors push it every tick.

use crate::quadrotor::{Motors, body_wrench};
use glam::{DQuat, DVec3};
use protocol::airframe::Airframe;
use rapier3d_f64::prelude::*;

/// Half the side of the square ground slab around the origin, m (top face at z = 0).
pub const GROUND_HALF_SIZE_M: f64 = 10_000.0;

/// Parameters of the physical world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsParams {
    /// Step, s. The tick is fixed at 2.5 ms; other values exist for tests of the plant.
    pub dt_s: f64,
    /// Gravity, m/s², down the world z axis.
    pub gravity_m_s2: f64,
    /// Friction coefficient of the ground and of the frames.
    pub friction: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            dt_s: protocol::TICK_S,
            gravity_m_s2: protocol::mission::STANDARD_GRAVITY_M_S2,
            friction: 0.8,
        }
    }
}

/// One UAV's physical state, as the world publishes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavState {
    /// Centre of mass, world frame, m.
    pub position_m: DVec3,
    /// Orientation `world_from_body`.
    pub world_from_body: DQuat,
    /// Velocity, world frame, m/s.
    pub vel_in_world_m_s: DVec3,
    /// Angular velocity, body frame, rad/s.
    pub rate_in_body_rad_s: DVec3,
    /// Thrust of each motor now, N.
    pub thrust_n: [f64; 4],
}

struct Uav {
    body: RigidBodyHandle,
    airframe: Airframe,
    motors: Motors,
    command: [f64; 4],
}

/// The physical world.
pub struct Physics {
    params: PhysicsParams,
    world: PhysicsWorld,
    uavs: Vec<Option<Uav>>,
}

impl Physics {
    /// An empty world with a ground plane.
    pub fn new(params: PhysicsParams) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -params.gravity_m_s2);
        world.integration_parameters.dt = params.dt_s;
        // Two solver substeps instead of rapier's four: at a 2.5 ms step resting and landing
        // contacts stay stable, and a flying UAV costs 15 % less.
        world.integration_parameters.num_solver_iterations = 2;
        // A slab rather than a half-space: the half-space's bounding box overlaps every body,
        // which makes the narrow phase test every flying UAV against the ground each step.
        let ground = ColliderBuilder::cuboid(GROUND_HALF_SIZE_M, GROUND_HALF_SIZE_M, 1.0)
            .translation(Vector::new(0.0, 0.0, -1.0))
            .friction(params.friction);
        world.insert_collider(ground, None);
        Self {
            params,
            world,
            uavs: Vec::new(),
        }
    }

    /// Adds a UAV with its frame's bottom `frame_bottom_m` (x, y, height above ground) and yaw
    /// `yaw_rad`; returns its slot.
    pub fn add_uav(&mut self, airframe: Airframe, frame_bottom_m: [f64; 3], yaw_rad: f64) -> usize {
        let [hx, hy, hz] = airframe.frame_half_extents_m;
        let centre = DVec3::new(frame_bottom_m[0], frame_bottom_m[1], frame_bottom_m[2] + hz);
        let mass = MassProperties::new(
            Vector::ZERO,
            airframe.mass_kg,
            Vector::from_array(airframe.inertia_kg_m2),
        );
        let body = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(centre, DQuat::from_rotation_z(yaw_rad)))
            .additional_mass_properties(mass)
            .can_sleep(false)
            .build();
        // The collider has no density: mass and inertia are the airframe's, not the box's.
        let frame = ColliderBuilder::cuboid(hx, hy, hz)
            .density(0.0)
            .friction(self.params.friction);
        let (handle, _) = self.world.insert(body, frame);
        self.uavs.push(Some(Uav {
            body: handle,
            airframe,
            motors: Motors::default(),
            command: [0.0; 4],
        }));
        self.uavs.len() - 1
    }

    /// Sets the motor commands (0..1) that hold until the next call.
    pub fn set_command(&mut self, slot: usize, motors: [f32; 4]) {
        if let Some(Some(uav)) = self.uavs.get_mut(slot) {
            uav.command = motors.map(|m| if m.is_finite() { f64::from(m) } else { 0.0 });
        }
    }

    /// Removes a UAV's body; its slot stays empty.
    pub fn remove_uav(&mut self, slot: usize) {
        if let Some(uav) = self.uavs.get_mut(slot).and_then(Option::take) {
            self.world.remove_body_with_colliders(uav.body, true);
        }
    }

    /// One step: motors, forces, rapier.
    pub fn step(&mut self) {
        let dt = self.params.dt_s;
        for uav in self.uavs.iter_mut().flatten() {
            let Some(body) = self.world.bodies.get_mut(uav.body) else {
                continue;
            };
            uav.motors.update(uav.command, &uav.airframe, dt);
            let world_from_body = *body.rotation();
            let rate_in_body = world_from_body.inverse() * body.angvel();
            let (force_in_body, torque_in_body) =
                body_wrench(&uav.airframe, uav.motors.thrust_n, rate_in_body);
            let drag = -uav.airframe.linear_drag_n_per_m_s * body.linvel();
            body.reset_forces(false);
            body.reset_torques(false);
            body.add_force(world_from_body * force_in_body + drag, true);
            body.add_torque(world_from_body * torque_in_body, true);
        }
        self.world.step();
    }

    /// The state of the UAV in `slot`; `None` once removed.
    pub fn uav_state(&self, slot: usize) -> Option<UavState> {
        let uav = self.uavs.get(slot)?.as_ref()?;
        let body = self.world.bodies.get(uav.body)?;
        let world_from_body = *body.rotation();
        Some(UavState {
            position_m: body.translation(),
            world_from_body,
            vel_in_world_m_s: body.linvel(),
            rate_in_body_rad_s: world_from_body.inverse() * body.angvel(),
            thrust_n: uav.motors.thrust_n,
        })
    }

    /// Number of slots (removed UAVs included).
    pub fn slots(&self) -> usize {
        self.uavs.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world_with(airframe: Airframe, height_m: f64) -> (Physics, usize) {
        let mut p = Physics::new(PhysicsParams::default());
        let slot = p.add_uav(airframe, [0.0, 0.0, height_m], 0.0);
        (p, slot)
    }

    #[test]
    fn free_fall_matches_g() {
        let a = Airframe::iris();
        let (mut p, slot) = world_with(
            Airframe {
                linear_drag_n_per_m_s: 0.0,
                ..a
            },
            100.0,
        );
        let z0 = p.uav_state(slot).unwrap().position_m.z;
        let steps = 400; // 1 s
        for _ in 0..steps {
            p.step();
        }
        let s = p.uav_state(slot).unwrap();
        let t = steps as f64 * protocol::TICK_S;
        let g = PhysicsParams::default().gravity_m_s2;
        assert!(
            (s.vel_in_world_m_s.z + g * t).abs() < 1e-6,
            "{}",
            s.vel_in_world_m_s.z
        );
        // Semi-implicit Euler falls a little further than ½gt² (by g·t·dt/2).
        let fallen = z0 - s.position_m.z;
        assert!(
            (fallen - 0.5 * g * t * t).abs() < g * t * protocol::TICK_S,
            "{fallen}"
        );
    }

    #[test]
    fn hover_thrust_equals_weight() {
        for a in [Airframe::crazyflie(), Airframe::iris()] {
            let (mut p, slot) = world_with(a, 10.0);
            let hover =
                a.weight_n(PhysicsParams::default().gravity_m_s2) / 4.0 / a.max_thrust_per_motor_n;
            // Let the motors spin up while holding the body, then release it.
            p.uavs[slot].as_mut().unwrap().motors.thrust_n = [hover * a.max_thrust_per_motor_n; 4];
            p.set_command(slot, [hover as f32; 4]);
            let z0 = p.uav_state(slot).unwrap().position_m.z;
            for _ in 0..400 {
                p.step();
            }
            let s = p.uav_state(slot).unwrap();
            // f32 commands leave a residual of about 1e-7 of the weight.
            assert!(
                s.vel_in_world_m_s.length() < 1e-5,
                "{:?}",
                s.vel_in_world_m_s
            );
            assert!((s.position_m.z - z0).abs() < 1e-5);
            let total: f64 = s.thrust_n.iter().sum();
            assert!((total - a.weight_n(9.80665)).abs() < 1e-6 * a.weight_n(9.80665));
        }
    }

    #[test]
    fn standing_on_the_ground_stays_put() {
        let (mut p, slot) = world_with(Airframe::crazyflie(), 0.0);
        for _ in 0..400 {
            p.step();
        }
        let s = p.uav_state(slot).unwrap();
        let hz = Airframe::crazyflie().frame_half_extents_m[2];
        assert!((s.position_m.z - hz).abs() < 2e-3, "{}", s.position_m.z);
        assert!(s.vel_in_world_m_s.length() < 1e-3);
    }

    #[test]
    fn differential_thrust_rolls_the_right_way() {
        let a = Airframe::crazyflie();
        let (mut p, slot) = world_with(a, 10.0);
        // Left motors (1, 2) stronger: the left side rises, a positive roll.
        p.set_command(slot, [0.4, 0.6, 0.6, 0.4]);
        for _ in 0..40 {
            p.step();
        }
        let s = p.uav_state(slot).unwrap();
        assert!(s.rate_in_body_rad_s.x > 0.0, "{:?}", s.rate_in_body_rad_s);
        assert!(s.rate_in_body_rad_s.y.abs() < 1e-9);
    }

    #[test]
    fn removed_uavs_leave_the_world() {
        let (mut p, slot) = world_with(Airframe::crazyflie(), 1.0);
        p.remove_uav(slot);
        assert!(p.uav_state(slot).is_none());
        p.step();
        assert_eq!(p.slots(), 1);
    }
}
