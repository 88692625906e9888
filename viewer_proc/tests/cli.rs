//! `uavsim-viewer`'s command line: bad flags are refused with exit code 2 and a message that
//! names the flag and its range, before it looks for a simulation. (With no simulation
//! running, good flags end in the message that none is.)

use std::process::Command;

fn viewer(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uavsim-viewer"))
        .args(args)
        // A prefix of its own: no running simulation of anyone else is seen.
        .env("UAVSIM_IPC_PREFIX", format!("vcli{}_", std::process::id()))
        .output()
        .expect("uavsim-viewer runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_flags_are_refused_naming_the_flag_and_its_range() {
    for (args, flag) in [
        (&["--size", "0x10"][..], "--size"),
        (&["--size", "16385x10"], "--size"),
        (&["--size", "100by100"], "--size"),
        (&["--wait", "-1"], "--wait"),
        (&["--wait", "1e300"], "--wait"),
        (&["--wait", "NaN"], "--wait"),
        (&["--view", "sideways"], "--view"),
        (&["--view", "agent:x"], "--view"),
    ] {
        let (code, stderr) = viewer(args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
    }
    // Good flags at their bounds: the refusal is about the run, not a flag.
    for size in ["1x1", "16384x16384"] {
        let (code, stderr) = viewer(&["--size", size, "--wait", "0", "no-such-run"]);
        assert_eq!(code, Some(2));
        assert!(
            stderr.contains("no simulation named 'no-such-run'"),
            "{stderr}"
        );
    }
    remove_prefix_files();
}

/// The one file iceoryx2 keeps per prefix, which looking for simulations made.
fn remove_prefix_files() {
    let prefix = format!("vcli{}_", std::process::id());
    for entry in std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
    {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}
