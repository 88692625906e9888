//! Every number that crosses JSON comes back bit for bit: control requests (a pace, manual
//! axes) and any f64 written with serde_json and read again. serde_json's default parser
//! may move the last digit (9.512202879453477 came back as 9.512202879453476 before the
//! workspace turned on its `float_roundtrip` feature).

use proptest::prelude::*;
use protocol::control::{ControlRequest, MAX_PACE, MIN_PACE, ManualMode, parse_request};

#[path = "support/proptest_config.rs"]
mod proptest_config;
use proptest_config::config;

/// The values seen to move by an ulp without `float_roundtrip`.
const ONCE_MOVED: [f64; 1] = [9.512202879453477];

fn round_trip(value: f64) -> f64 {
    let text = serde_json::to_vec(&value).unwrap();
    serde_json::from_slice(&text).unwrap()
}

#[test]
fn the_pace_that_once_moved_comes_back_exactly() {
    for factor in ONCE_MOVED {
        let request = ControlRequest::Pace { factor };
        let text = serde_json::to_vec(&request).unwrap();
        let back = parse_request(&text).unwrap();
        let ControlRequest::Pace { factor: back } = back else {
            panic!("a pace read back as {back:?}");
        };
        assert_eq!(
            back.to_bits(),
            factor.to_bits(),
            "{factor} came back as {back}"
        );
    }
}

#[test]
fn the_edges_of_f64_come_back_exactly() {
    let edges = [
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0, // subnormal
        f64::from_bits(1),
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1.0 + f64::EPSILON,
        0.1,
        1.0 / 3.0,
        MIN_PACE,
        MAX_PACE,
    ];
    for value in edges {
        assert_eq!(round_trip(value).to_bits(), value.to_bits(), "{value:e}");
    }
}

proptest! {
    #![proptest_config(config(50_000))]

    #[test]
    fn any_finite_f64_comes_back_exactly(bits in any::<u64>()) {
        let value = f64::from_bits(bits);
        prop_assume!(value.is_finite());
        prop_assert_eq!(round_trip(value).to_bits(), bits);
    }

    #[test]
    fn any_pace_in_range_comes_back_exactly(factor in MIN_PACE..=MAX_PACE) {
        let text = serde_json::to_vec(&ControlRequest::Pace { factor }).unwrap();
        prop_assert_eq!(parse_request(&text), Ok(ControlRequest::Pace { factor }));
    }

    #[test]
    fn manual_axes_come_back_exactly(axes in prop::array::uniform4(-1.0f32..=1.0)) {
        let request = ControlRequest::Manual { agent: 1, mode: ManualMode::Attitude, axes };
        let text = serde_json::to_vec(&request).unwrap();
        let Ok(ControlRequest::Manual { axes: back, .. }) = parse_request(&text) else {
            panic!("a manual request was refused: {}", String::from_utf8_lossy(&text));
        };
        prop_assert_eq!(back.map(f32::to_bits), axes.map(f32::to_bits));
    }
}
