//! `uavsim-host` on its own: what it refuses before it opens any link. (Building this test
//! also builds the executable beside `uavsim`, where the end-to-end tests of the root
//! package, `tests/hosts.rs`, start it.)

use std::process::{Command, Stdio};

fn host(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uavsim-host"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_relay_refuses_bad_flags_with_exit_2() {
    let exe = env!("CARGO_BIN_EXE_uavsim-host");
    let cases: [(&[&str], &str); 5] = [
        (
            &["relay", "--connect", "127.0.0.1:7447", "--name", "b"],
            "--connect: expected tcp/ADDRESS:PORT or tls/ADDRESS:PORT (port 1 to 65535)",
        ),
        (
            &[
                "relay",
                "--connect",
                "tcp/127.0.0.1:7447",
                "--name",
                "world",
            ],
            "--name: 'world' is the world's own host",
        ),
        (
            &["relay", "--connect", "tcp/127.0.0.1:7447", "--name", ""],
            "--name: expected 1 to 32 letters",
        ),
        (
            &[
                "relay",
                "--connect",
                "tcp/127.0.0.1:7447",
                "--name",
                "b",
                "--run",
                "a/b",
            ],
            "--run: ",
        ),
        (
            &[
                "relay",
                "--connect",
                "tcp/127.0.0.1:7447",
                "--name",
                "b",
                "--key-file",
                "/nonexistent/key",
            ],
            "--key-file: cannot read /nonexistent/key",
        ),
    ];
    for (args, why) in cases {
        let (code, stderr) = host(args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(why), "{args:?}: {stderr}");
    }
    let (code, stderr) = host(&[
        "relay",
        "--connect",
        "tcp/127.0.0.1:7447",
        "--name",
        "b",
        "--uavsim-exe",
        exe.trim_end_matches("uavsim-host"),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("--uavsim-exe"), "{stderr}");
}

#[test]
fn a_gateway_without_its_launch_description_says_so() {
    let (code, stderr) = host(&["gateway", "--run", "r"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("host gateway"), "{stderr}");
}
