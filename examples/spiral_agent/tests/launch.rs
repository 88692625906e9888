//! The executable refuses to run without a launch description (it is started by the world),
//! with a clear message and exit code 2. Flying it is tested end to end in the workspace's
//! `tests/` (which this test also makes cargo build).

use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn refuses_garbage_on_stdin() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spiral_agent"))
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"not json").unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("launch description"), "{stderr}");
    assert!(stderr.contains("uavsim run"), "{stderr}");
}
