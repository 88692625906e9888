//! The results of shipped missions, pinned: a new feature with its default settings must
//! leave every existing mission's results byte for byte as they were. The digests are those
//! of the files the simulator wrote before the `logDistance` radio, the swarm metrics and
//! the structure work of issue 25 (commit 807bbe8), for short runs of three shipped
//! missions; `mission.json` is left out (it holds resolved paths of this checkout).
//!
//! A change that is meant to change these results changes these digests, and says why in
//! its commit.

mod common;

use common::*;
use std::path::Path;

/// FNV-1a, 64 bits: a digest with no dependency, enough to tell two files apart.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Runs `configs/<name>.ini` for `duration_s` from the checkout (the mission named as
/// written, so that `summary.json` holds no path of this machine) and checks each file's
/// digest.
fn check(sb: &Sandbox, name: &str, duration_s: &str, expected: &[(&str, u64)]) {
    let out = sb.out(name);
    let run = sb
        .uavsim()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("run")
        .arg(format!("configs/{name}.ini"))
        .args(["--duration", duration_s, "--quiet", "--name"])
        .arg(format!("{}golden-{name}", sb.prefix))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&run);
    for (file, digest) in expected {
        let bytes = std::fs::read(out.join(file)).unwrap();
        assert_eq!(
            fnv1a(&bytes),
            *digest,
            "configs/{name}.ini, {duration_s} s: {file} is not what it was ({} bytes)",
            bytes.len()
        );
    }
}

#[test]
fn shipped_missions_give_the_results_they_always_gave() {
    let sb = Sandbox::new("golden");
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .is_dir()
    );
    check(
        &sb,
        "radio_demo",
        "2",
        &[
            ("summary.json", 0x906b_3bef_a5d7_d5a4),
            ("trajectories.csv", 0xbded_cbd2_782c_0309),
            ("radio_traffic.csv", 0x0aeb_b7e1_d0ea_edc8),
        ],
    );
    check(
        &sb,
        "flocking",
        "20",
        &[
            ("summary.json", 0x9805_2706_1567_aceb),
            ("trajectories.csv", 0xf163_86c5_126d_372a),
            ("radio_traffic.csv", 0x5980_9f81_6f2a_47ca),
            ("coverage.csv", 0xa110_8ce1_3097_5690),
        ],
    );
    check(
        &sb,
        "faults_demo",
        "6",
        &[
            ("summary.json", 0xf1eb_6e3f_025a_0cab),
            ("trajectories.csv", 0xd80e_3ac3_8075_a97d),
            ("radio_traffic.csv", 0x4d00_8beb_52aa_cd74),
        ],
    );
    sb.assert_nothing_left();
}
