//! Frame and angle conventions: world ENU (x east, y north, z up), body FLU (x forward,
//! y left, z up). Mission files give headings in degrees clockwise from north; inside, yaw is
//! radians counter-clockwise from east (the ENU convention). Convert only at the boundary.

use core::f64::consts::PI;

/// Yaw (rad, CCW from east, in (-π, π]) of a heading (deg, clockwise from north).
pub fn yaw_from_heading_deg(heading_deg: f64) -> f64 {
    wrap_pi((90.0 - heading_deg).to_radians())
}

/// Heading (deg, clockwise from north, in [0, 360)) of a yaw (rad, CCW from east).
pub fn heading_deg_from_yaw(yaw_rad: f64) -> f64 {
    (90.0 - yaw_rad.to_degrees()).rem_euclid(360.0)
}

/// An angle wrapped into (-π, π].
pub fn wrap_pi(angle_rad: f64) -> f64 {
    // Already wrapped, as a controller's angles almost always are: returned as it is, without
    // a floating remainder (a library call, a tenth of an agent's control step).
    if angle_rad > -PI && angle_rad <= PI {
        return angle_rad;
    }
    let wrapped = (angle_rad + PI).rem_euclid(2.0 * PI) - PI;
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn headings_map_to_enu_yaw() {
        assert!(close(yaw_from_heading_deg(0.0), PI / 2.0)); // north
        assert!(close(yaw_from_heading_deg(90.0), 0.0)); // east
        assert!(close(yaw_from_heading_deg(180.0), -PI / 2.0)); // south
        assert!(close(yaw_from_heading_deg(270.0), PI)); // west
        for h in [0.0, 45.0, 60.0, 179.0, 300.0] {
            assert!(close(heading_deg_from_yaw(yaw_from_heading_deg(h)), h));
        }
    }

    #[test]
    fn wrap_stays_in_range() {
        assert!(close(wrap_pi(3.0 * PI), PI));
        assert!(close(wrap_pi(-PI), PI));
        assert!(close(wrap_pi(0.5), 0.5));
        for a in [0.0, -0.0, 1e-300, -3.0, 3.1, PI] {
            assert_eq!(wrap_pi(a).to_bits(), a.to_bits(), "{a}");
        }
        assert!(close(wrap_pi(-PI - 1e-9), PI - 1e-9));
        assert!(close(wrap_pi(-2.0 * PI - 0.5), -0.5));
    }
}
