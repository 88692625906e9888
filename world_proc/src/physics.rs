//! The rigid-body world: rapier, ENU (gravity along −z), the ground (a flat slab at z = 0, or
//! a terrain mesh), static obstacles, and one dynamic body per UAV whose motors push it every
//! tick. Contacts are reported per step: UAV with UAV, and UAV with terrain or obstacle.

use crate::quadrotor::{Motors, body_wrench};
use crate::wind::Wind;
use glam::{DQuat, DVec3};
use model::airframe::Airframe;
use model::wire::fault_bits;
use rapier3d_f64::prelude::*;
use std::sync::Mutex;

/// Half the side of the square ground slab around the origin, m (top face at z = 0).
pub const GROUND_HALF_SIZE_M: f64 = 10_000.0;

/// `user_data` of static colliders; a UAV's collider carries its slot + 1.
const STATIC: u128 = 0;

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
            dt_s: model::TICK_S,
            gravity_m_s2: model::STANDARD_GRAVITY_M_S2,
            friction: 0.8,
        }
    }
}

pub use mission::obj::{Geometry, PlacedMesh};

/// A contact that began during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// Two UAVs touched.
    Uavs {
        /// One slot.
        a: usize,
        /// The other.
        b: usize,
    },
    /// A UAV touched the terrain or an obstacle.
    Static {
        /// The UAV's slot.
        slot: usize,
        /// Its speed just before the step, m/s.
        speed_m_s: f64,
    },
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
    /// Battery charge left, 0..1.
    pub battery_fraction: f64,
    /// Active faults, [`fault_bits`].
    pub faults: u32,
}

impl UavState {
    /// Angle between the body's z axis and the world's, degrees.
    pub fn tilt_deg(&self) -> f64 {
        (self.world_from_body * DVec3::Z)
            .z
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }
}

struct Uav {
    body: RigidBodyHandle,
    airframe: Airframe,
    motors: Motors,
    command: [f64; 4],
    failed_motor: Option<usize>,
    battery_wh: f64,
    drain_factor: f64,
    /// Static colliders it touches now.
    touching_static: u32,
    /// Set once its agent is dead: steps its motors still hold the last command (`Some(0)`:
    /// they are off). `None` while it flies.
    failsafe_steps: Option<u64>,
}

impl Uav {
    fn faults(&self) -> u32 {
        let mut bits = 0;
        if self.failed_motor.is_some() {
            bits |= fault_bits::PROPELLER;
        }
        if self.drain_factor > 1.0 {
            bits |= fault_bits::BATTERY_DRAIN;
        }
        if self.battery_wh <= 0.0 {
            bits |= fault_bits::BATTERY_EMPTY;
        }
        bits
    }
}

/// Collects rapier's collision events of a step.
#[derive(Default)]
struct Collector {
    events: Mutex<Vec<CollisionEvent>>,
}

impl EventHandler for Collector {
    fn handle_collision_event(
        &self,
        _: &RigidBodySet,
        _: &ColliderSet,
        event: CollisionEvent,
        _: Option<&ContactPair>,
    ) {
        if let Ok(mut events) = self.events.lock() {
            events.push(event);
        }
    }

    fn handle_contact_force_event(
        &self,
        _: f64,
        _: &RigidBodySet,
        _: &ColliderSet,
        _: &ContactPair,
        _: f64,
    ) {
    }

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}

/// The physical world.
pub struct Physics {
    params: PhysicsParams,
    world: PhysicsWorld,
    uavs: Vec<Option<Uav>>,
    collector: Collector,
    contacts: Vec<Contact>,
    speeds_m_s: Vec<f64>,
    /// The air; `None` is calm air, where drag acts on the velocity itself (the same
    /// numbers as before wind existed).
    wind: Option<Wind>,
}

fn to_vertices(p: &PlacedMesh) -> Vec<Vector> {
    p.world_vertices_m()
}

impl Physics {
    /// A world with `geometry`; flat ground when it has no terrain.
    pub fn new(params: PhysicsParams, geometry: &Geometry) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -params.gravity_m_s2);
        world.integration_parameters.dt = params.dt_s;
        // Two solver substeps instead of rapier's four: at a 2.5 ms step resting and landing
        // contacts stay stable, and a flying UAV costs 15 % less.
        world.integration_parameters.num_solver_iterations = 2;
        let mut statics: Vec<ColliderBuilder> = Vec::new();
        match &geometry.terrain {
            Some(mesh) => {
                let placed = PlacedMesh {
                    mesh: mesh.clone(),
                    position_m: [0.0; 3],
                    yaw_rad: 0.0,
                    scale: 1.0,
                };
                if let Ok(c) =
                    ColliderBuilder::trimesh(to_vertices(&placed), mesh.triangles.clone())
                {
                    statics.push(c);
                }
            }
            // A slab rather than a half-space: the half-space's bounding box overlaps every
            // body, which makes the narrow phase test every flying UAV against the ground.
            None => statics.push(
                ColliderBuilder::cuboid(GROUND_HALF_SIZE_M, GROUND_HALF_SIZE_M, 1.0)
                    .translation(Vector::new(0.0, 0.0, -1.0)),
            ),
        }
        for obstacle in &geometry.obstacles {
            if let Ok(c) =
                ColliderBuilder::trimesh(to_vertices(obstacle), obstacle.mesh.triangles.clone())
            {
                statics.push(c);
            }
        }
        for c in statics {
            world.insert_collider(c.friction(params.friction).user_data(STATIC), None);
        }
        Self {
            params,
            world,
            uavs: Vec::new(),
            collector: Collector::default(),
            contacts: Vec::new(),
            speeds_m_s: Vec::new(),
            wind: None,
        }
    }

    /// Height of the terrain or obstacles under (x, y), m: the highest static surface.
    pub fn ground_height_m(&self, x: f64, y: f64) -> f64 {
        const FROM_M: f64 = 100_000.0;
        let ray = Ray::new(Vector::new(x, y, FROM_M), Vector::new(0.0, 0.0, -1.0));
        let mut best: Option<f64> = None;
        for (_, collider) in self.world.colliders.iter() {
            if collider.user_data != STATIC {
                continue;
            }
            if let Some(toi) =
                collider
                    .shape()
                    .cast_ray(collider.position(), &ray, 2.0 * FROM_M, true)
            {
                let z = FROM_M - toi;
                best = Some(best.map_or(z, |b: f64| b.max(z)));
            }
        }
        best.unwrap_or(0.0)
    }

    /// Adds a UAV with its frame's bottom `frame_bottom_m` (x, y, height above the ground or
    /// terrain below) and yaw `yaw_rad`; returns its slot.
    pub fn add_uav(&mut self, airframe: Airframe, frame_bottom_m: [f64; 3], yaw_rad: f64) -> usize {
        let [hx, hy, hz] = airframe.frame_half_extents_m;
        let ground = self.ground_height_m(frame_bottom_m[0], frame_bottom_m[1]);
        let centre = DVec3::new(
            frame_bottom_m[0],
            frame_bottom_m[1],
            ground + frame_bottom_m[2] + hz,
        );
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
        let slot = self.uavs.len();
        // The collider has no density: mass and inertia are the airframe's, not the box's.
        let frame = ColliderBuilder::cuboid(hx, hy, hz)
            .density(0.0)
            .friction(self.params.friction)
            .active_events(ActiveEvents::COLLISION_EVENTS)
            .user_data(slot as u128 + 1);
        let (handle, _) = self.world.insert(body, frame);
        self.uavs.push(Some(Uav {
            body: handle,
            airframe,
            motors: Motors::default(),
            command: [0.0; 4],
            failed_motor: None,
            battery_wh: airframe.battery_capacity_wh,
            drain_factor: 1.0,
            touching_static: 0,
            failsafe_steps: None,
        }));
        self.speeds_m_s.push(0.0);
        slot
    }

    /// The air every UAV flies in from now on; drag acts on the velocity relative to it.
    pub fn set_wind(&mut self, wind: Wind) {
        self.wind = Some(wind);
    }

    /// The wind, when the mission has one.
    pub fn wind(&self) -> Option<&Wind> {
        self.wind.as_ref()
    }

    /// Sets the motor commands (0..1) that hold until the next call.
    pub fn set_command(&mut self, slot: usize, motors: [f32; 4]) {
        if let Some(Some(uav)) = self.uavs.get_mut(slot) {
            uav.command = motors.map(|m| if m.is_finite() { f64::from(m) } else { 0.0 });
        }
    }

    /// Motor `motor` of `slot` gives no thrust from now on.
    pub fn fail_motor(&mut self, slot: usize, motor: usize) {
        if let Some(Some(uav)) = self.uavs.get_mut(slot) {
            uav.failed_motor = Some(motor.min(3));
            uav.motors.thrust_n[motor.min(3)] = 0.0;
        }
    }

    /// The battery of `slot` drains `factor` times faster from now on.
    pub fn set_drain_factor(&mut self, slot: usize, factor: f64) {
        if let Some(Some(uav)) = self.uavs.get_mut(slot) {
            uav.drain_factor = factor;
        }
    }

    /// True when `slot` cannot fly: a motor failed or the battery is empty.
    pub fn disabled(&self, slot: usize) -> bool {
        self.uavs
            .get(slot)
            .and_then(Option::as_ref)
            .is_some_and(|u| u.failed_motor.is_some() || u.battery_wh <= 0.0)
    }

    /// True when `slot` touches the terrain or an obstacle.
    pub fn touching_static(&self, slot: usize) -> bool {
        self.uavs
            .get(slot)
            .and_then(Option::as_ref)
            .is_some_and(|u| u.touching_static > 0)
    }

    /// The agent of `slot` is dead: its motors hold the last command for `hold_steps` more
    /// steps (0: off from the next step on), then stop, and the body falls under physics
    /// until the world takes it out ([`Physics::remove_uav`]). Continuous collision
    /// detection keeps a fast fall from passing through a thin terrain mesh.
    pub fn kill_motors_after(&mut self, slot: usize, hold_steps: u64) {
        if let Some(Some(uav)) = self.uavs.get_mut(slot) {
            uav.failsafe_steps = Some(hold_steps);
            if let Some(body) = self.world.bodies.get_mut(uav.body) {
                body.enable_ccd(true);
            }
        }
    }

    /// True when `slot` lies still on the terrain or an obstacle: touching it, its speed
    /// below `max_speed_m_s` and its rate below `max_rate_rad_s`.
    pub fn at_rest_on_static(&self, slot: usize, max_speed_m_s: f64, max_rate_rad_s: f64) -> bool {
        let Some(uav) = self.uavs.get(slot).and_then(Option::as_ref) else {
            return false;
        };
        uav.touching_static > 0
            && self.world.bodies.get(uav.body).is_some_and(|b| {
                b.linvel().length() < max_speed_m_s && b.angvel().length() < max_rate_rad_s
            })
    }

    /// Removes a UAV's body; its slot stays empty.
    pub fn remove_uav(&mut self, slot: usize) {
        if let Some(uav) = self.uavs.get_mut(slot).and_then(Option::take) {
            self.world.remove_body_with_colliders(uav.body, true);
        }
    }

    /// One step: battery, motors, forces, rapier; then the contacts that began, in
    /// [`Physics::contacts`].
    pub fn step(&mut self) {
        let dt = self.params.dt_s;
        for (slot, entry) in self.uavs.iter_mut().enumerate() {
            let Some(uav) = entry else { continue };
            let Some(body) = self.world.bodies.get_mut(uav.body) else {
                continue;
            };
            // A dead agent's last command holds for the failsafe delay, then the motors stop.
            match &mut uav.failsafe_steps {
                Some(0) => uav.command = [0.0; 4],
                Some(n) => *n -= 1,
                None => {}
            }
            let mut command = uav.command;
            if uav.battery_wh <= 0.0 {
                command = [0.0; 4];
            }
            if let Some(m) = uav.failed_motor {
                command[m] = 0.0;
            }
            uav.motors.update(command, &uav.airframe, dt);
            if let Some(m) = uav.failed_motor {
                uav.motors.thrust_n[m] = 0.0;
            }
            if uav.battery_wh > 0.0 {
                let used_wh =
                    uav.airframe.power_w(uav.motors.thrust_n) * uav.drain_factor * dt / 3600.0;
                uav.battery_wh = (uav.battery_wh - used_wh).max(0.0);
            }
            let world_from_body = *body.rotation();
            let rate_in_body = world_from_body.inverse() * body.angvel();
            let (force_in_body, torque_in_body) =
                body_wrench(&uav.airframe, uav.motors.thrust_n, rate_in_body);
            let drag = match &mut self.wind {
                None => -uav.airframe.linear_drag_n_per_m_s * body.linvel(),
                Some(wind) => {
                    let air = wind.air_velocity(slot, body.translation(), body.linvel(), dt);
                    -uav.airframe.linear_drag_n_per_m_s * (body.linvel() - air)
                }
            };
            body.reset_forces(false);
            body.reset_torques(false);
            body.add_force(world_from_body * force_in_body + drag, true);
            body.add_torque(world_from_body * torque_in_body, true);
            self.speeds_m_s[slot] = body.linvel().length();
        }
        if let Some(wind) = &mut self.wind {
            wind.end_step();
        }
        self.world.step_with_events(&(), &self.collector);
        self.contacts.clear();
        let events = match self.collector.events.lock() {
            Ok(mut events) => std::mem::take(&mut *events),
            Err(_) => Vec::new(),
        };
        for event in events {
            let data = |h: ColliderHandle| self.world.colliders.get(h).map(|c| c.user_data);
            let (Some(a), Some(b)) = (data(event.collider1()), data(event.collider2())) else {
                continue;
            };
            match (a, b, event.started()) {
                (STATIC, STATIC, _) => {}
                (STATIC, uav, started) | (uav, STATIC, started) => {
                    let slot = (uav - 1) as usize;
                    if let Some(Some(u)) = self.uavs.get_mut(slot) {
                        if started {
                            u.touching_static += 1;
                            self.contacts.push(Contact::Static {
                                slot,
                                speed_m_s: self.speeds_m_s[slot],
                            });
                        } else {
                            u.touching_static = u.touching_static.saturating_sub(1);
                        }
                    }
                }
                (a, b, true) => self.contacts.push(Contact::Uavs {
                    a: (a - 1) as usize,
                    b: (b - 1) as usize,
                }),
                _ => {}
            }
        }
    }

    /// The contacts that began during the last step.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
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
            battery_fraction: if uav.airframe.battery_capacity_wh > 0.0 {
                uav.battery_wh / uav.airframe.battery_capacity_wh
            } else {
                0.0
            },
            faults: uav.faults(),
        })
    }

    /// Number of slots (removed UAVs included).
    pub fn slots(&self) -> usize {
        self.uavs.len()
    }
}

#[cfg(test)]
mod tests;
