//! Like every agent executable, the intruder refuses to run without a launch description.
//! What it sends is tested end to end in the workspace's `tests/intruder.rs` (this test also
//! makes cargo build the binary those tests start).

use std::process::{Command, Stdio};

#[test]
fn refuses_to_run_without_a_launch_description() {
    let out = Command::new(env!("CARGO_BIN_EXE_intruder"))
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("launch description"));
}
