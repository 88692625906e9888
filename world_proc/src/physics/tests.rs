use super::*;
use mission::obj::Mesh;

fn world_with(airframe: Airframe, height_m: f64) -> (Physics, usize) {
    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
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
    let t = steps as f64 * model::TICK_S;
    let g = PhysicsParams::default().gravity_m_s2;
    assert!(
        (s.vel_in_world_m_s.z + g * t).abs() < 1e-6,
        "{}",
        s.vel_in_world_m_s.z
    );
    // Semi-implicit Euler falls a little further than ½gt² (by g·t·dt/2).
    let fallen = z0 - s.position_m.z;
    assert!(
        (fallen - 0.5 * g * t * t).abs() < g * t * model::TICK_S,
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

fn box_mesh(half: [f64; 3]) -> Mesh {
    let [x, y, z] = half;
    let vertices = vec![
        [-x, -y, -z],
        [x, -y, -z],
        [x, y, -z],
        [-x, y, -z],
        [-x, -y, z],
        [x, -y, z],
        [x, y, z],
        [-x, y, z],
    ];
    let triangles = vec![
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    Mesh {
        vertices,
        triangles,
    }
}

#[test]
fn uavs_start_on_the_terrain_under_them() {
    // A 2 m high block as the terrain at x in -5..5: a UAV over it starts on top.
    let geometry = Geometry {
        terrain: Some(box_mesh([5.0, 5.0, 1.0])),
        obstacles: vec![],
    };
    let mut p = Physics::new(PhysicsParams::default(), &geometry);
    assert!((p.ground_height_m(0.0, 0.0) - 1.0).abs() < 1e-9);
    assert_eq!(p.ground_height_m(50.0, 0.0), 0.0, "nothing below: z = 0");
    let slot = p.add_uav(Airframe::crazyflie(), [0.0, 0.0, 0.0], 0.0);
    for _ in 0..200 {
        p.step();
    }
    let z = p.uav_state(slot).unwrap().position_m.z;
    assert!(
        (z - (1.0 + Airframe::crazyflie().frame_half_extents_m[2])).abs() < 2e-3,
        "{z}"
    );
    assert!(p.touching_static(slot));
}

#[test]
fn contacts_are_reported_with_the_speed_before_impact() {
    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
    let no_drag = Airframe {
        linear_drag_n_per_m_s: 0.0,
        ..Airframe::crazyflie()
    };
    let falling = p.add_uav(no_drag, [0.0, 0.0, 1.25], 0.0);
    let mut impact = None;
    for _ in 0..400 {
        p.step();
        for c in p.contacts() {
            if let Contact::Static { slot, speed_m_s } = *c {
                assert_eq!(slot, falling);
                impact.get_or_insert(speed_m_s);
            }
        }
    }
    // Free fall of 1.25 m: 4.95 m/s.
    let speed = impact.expect("no contact with the ground");
    assert!(
        (speed - (2.0f64 * 9.80665 * 1.25).sqrt()).abs() < 0.1,
        "{speed}"
    );
}

#[test]
fn two_uavs_that_touch_are_reported() {
    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
    let a = p.add_uav(Airframe::crazyflie(), [0.0, 0.0, 5.0], 0.0);
    let b = p.add_uav(Airframe::crazyflie(), [0.0, 0.0, 5.5], 0.0);
    // The lower one pushes up at full power into the upper one, which falls.
    p.set_command(a, [1.0; 4]);
    let mut touched = false;
    for _ in 0..400 {
        p.step();
        touched |= p
            .contacts()
            .iter()
            .any(|c| *c == Contact::Uavs { a, b } || *c == Contact::Uavs { a: b, b: a });
    }
    assert!(touched);
}

#[test]
fn a_failed_motor_gives_no_thrust_and_an_empty_battery_stops_all() {
    let a = Airframe::crazyflie();
    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
    let slot = p.add_uav(a, [0.0, 0.0, 10.0], 0.0);
    p.set_command(slot, [0.5; 4]);
    p.fail_motor(slot, 2);
    for _ in 0..100 {
        p.step();
    }
    let s = p.uav_state(slot).unwrap();
    assert_eq!(s.thrust_n[2], 0.0);
    assert!(s.thrust_n[0] > 0.0);
    assert_eq!(s.faults & fault_bits::PROPELLER, fault_bits::PROPELLER);
    assert!(p.disabled(slot));

    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
    let slot = p.add_uav(a, [0.0, 0.0, 10.0], 0.0);
    let hover = (a.weight_n(9.80665) / 4.0 / a.max_thrust_per_motor_n) as f32;
    p.set_command(slot, [hover; 4]);
    p.set_drain_factor(slot, 2000.0);
    let mut emptied = None;
    for tick in 0..4000 {
        p.step();
        let s = p.uav_state(slot).unwrap();
        if s.battery_fraction == 0.0 {
            emptied.get_or_insert(tick);
            assert_ne!(s.faults & fault_bits::BATTERY_EMPTY, 0);
        }
    }
    // 8 minutes of hover at 2000 times the drain: about 0.25 s.
    let tick = emptied.expect("battery never emptied");
    assert!((60..140).contains(&tick), "{tick}");
    assert!(
        p.uav_state(slot)
            .unwrap()
            .thrust_n
            .iter()
            .all(|t| *t < 1e-6)
    );
    assert!(p.disabled(slot));
}

#[test]
fn the_battery_drains_with_the_power_drawn() {
    let a = Airframe::iris();
    let mut p = Physics::new(PhysicsParams::default(), &Geometry::default());
    let slot = p.add_uav(a, [0.0, 0.0, 0.0], 0.0);
    for _ in 0..4000 {
        p.step();
    }
    // Motors off on the ground for 10 s: only the avionics.
    let used = (1.0 - p.uav_state(slot).unwrap().battery_fraction) * a.battery_capacity_wh;
    assert!(
        (used - a.avionics_power_w * 10.0 / 3600.0).abs() < 1e-9,
        "{used}"
    );
}

/// A hovering Crazyflie whose motors spin at hover thrust, with that command held.
fn hovering(height_m: f64) -> (Physics, usize) {
    let a = Airframe::crazyflie();
    let (mut p, slot) = world_with(a, height_m);
    let hover = a.weight_n(PhysicsParams::default().gravity_m_s2) / 4.0 / a.max_thrust_per_motor_n;
    p.uavs[slot].as_mut().unwrap().motors.thrust_n = [hover * a.max_thrust_per_motor_n; 4];
    p.set_command(slot, [hover as f32; 4]);
    (p, slot)
}

#[test]
fn a_dead_uav_holds_its_last_command_for_the_failsafe_delay_then_falls_to_rest() {
    let (mut p, slot) = hovering(5.0);
    let z0 = p.uav_state(slot).unwrap().position_m.z;
    p.kill_motors_after(slot, 200);
    for _ in 0..200 {
        p.step();
    }
    // Held for 0.5 s: still hovering.
    let s = p.uav_state(slot).unwrap();
    assert!((s.position_m.z - z0).abs() < 1e-4, "{}", s.position_m.z);
    assert!(!p.at_rest_on_static(slot, 0.05, 0.5));
    // Then the motors stop and it falls; well within 3 s it lies on the ground.
    let mut rested_after = None;
    for step in 0..1200 {
        p.step();
        if p.at_rest_on_static(slot, 0.05, 0.5) {
            rested_after = Some(step);
            break;
        }
    }
    let s = p.uav_state(slot).unwrap();
    assert!(rested_after.is_some(), "never came to rest: {s:?}");
    assert!(s.thrust_n.iter().all(|t| *t < 1e-6), "{:?}", s.thrust_n);
    let hz = Airframe::crazyflie().frame_half_extents_m[2];
    assert!(s.position_m.z < hz + 0.01, "{}", s.position_m.z);
}

#[test]
fn with_no_delay_the_motors_stop_at_the_next_step() {
    let (mut p, slot) = hovering(5.0);
    p.kill_motors_after(slot, 0);
    p.step();
    let a = Airframe::crazyflie();
    let hover_n = a.weight_n(9.80665) / 4.0;
    // The thrust decays with the motors' fall time constant from the first step on.
    let s = p.uav_state(slot).unwrap();
    assert!(s.thrust_n.iter().all(|t| *t < hover_n), "{:?}", s.thrust_n);
    assert!(s.vel_in_world_m_s.z < 0.0);
}
