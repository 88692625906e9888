//! `run.mcap` from a real run: the same bytes twice, and no other file changed by it (the
//! official reader checks its messages in python/tests/test_mcap.py).

mod common;

use common::*;

#[test]
fn the_log_is_the_same_bytes_twice_and_changes_no_other_file() {
    let sb = Sandbox::new("mcap-twice");
    let on = sb.mission("on.ini", &hover_mission(3, 1.0, 6.0, "mcap=true"));
    assert_success(&sb.run(&on, "a", "mcap-a", 60));
    assert_success(&sb.run(&on, "b", "mcap-b", 60));
    // The same file with the key turned off from the command line.
    let off = sb.spawn_run(&on, "off", "mcap-off", &["--set", "Global.mcap=false"]);
    assert_success(&wait_output(off, 60));
    let mut with_log: Vec<&str> = RUN_FILES.to_vec();
    with_log.push("run.mcap");
    with_log.sort();
    assert_identical_results(&sb.out("a"), &sb.out("b"), &with_log);
    let log = std::fs::read(sb.out("a").join("run.mcap")).unwrap();
    assert!(log.starts_with(b"\x89MCAP0\r\n") && log.ends_with(b"\x89MCAP0\r\n"));
    // Without the key: no log, and every other file but mission.json the same.
    assert_eq!(
        names_in(&sb.out("off")).len() + 1,
        names_in(&sb.out("a")).len()
    );
    for (name, bytes) in files_of(&sb.out("off")) {
        if name != "mission.json" {
            assert!(
                std::fs::read(sb.out("a").join(&name)).unwrap() == bytes,
                "{name} changed with the log on"
            );
        }
    }
    sb.assert_nothing_left();
}
