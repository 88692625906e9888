//! The viewer with real processes: screenshots of a known state (offscreen, through lavapipe
//! on a machine without a GPU), viewers attaching and detaching during a run without changing
//! its results, a window killed with SIGKILL (under xvfb), and the viewer's control path:
//! pause, step, kill and flying a UAV by hand.
//!
//! A machine with only a Rust toolchain lacks a graphics adapter and a virtual X server: the
//! tests that need them are skipped there and named at the end, with the command that
//! installs them ([`optional`]); CI makes them mandatory.

mod common;
mod optional;

use common::*;
use optional::{Need, Test};
use std::path::Path;
use std::time::{Duration, Instant};
use viewer_proc::camera::ViewKind;
use viewer_proc::views::View;

/// Three hovering UAVs at known places, paused at tick 0 until resumed.
fn known_state() -> String {
    "[Global]\nbehaviour=hover\nautoStart=false\nduration=5\nseed=2\n\n[UavAgents]\nsize=3\n\
     1\\agentId=1\n1\\initialPos=@Point(-5 0)\n2\\agentId=2\n2\\initialPos=@Point(5 0)\n\
     3\\agentId=3\n3\\initialPos=@Point(0 8)\n"
        .to_string()
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    pixels.truncate(info.buffer_size());
    (info.width, info.height, pixels)
}

fn pixel(pixels: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
    let i = ((y * width + x) * 4) as usize;
    [pixels[i], pixels[i + 1], pixels[i + 2]]
}

/// True when a pixel of the UAV colour of `slot` (as lit, a little darker at most) lies
/// within `radius` of (x, y), or anywhere when `near` is `None`.
fn has_uav_pixel(
    pixels: &[u8],
    w: u32,
    h: u32,
    slot: usize,
    near: Option<(f64, f64, i32)>,
) -> bool {
    let want = viewer_proc::render::uav_color(slot).map(|c| c * 255.0);
    let matches = |x: u32, y: u32| {
        let px = pixel(pixels, w, x, y);
        let k = (0..3)
            .max_by(|a, b| want[*a].total_cmp(&want[*b]))
            .unwrap_or(0);
        let ratio = f32::from(px[k]) / want[k].max(1.0);
        (0.6..1.05).contains(&ratio)
            && (0..3).all(|c| (f32::from(px[c]) - want[c] * ratio).abs() < 25.0)
    };
    match near {
        Some((x, y, r)) => (-r..=r).any(|dx| {
            (-r..=r).any(|dy| {
                let (px, py) = (x as i32 + dx, y as i32 + dy);
                px >= 0
                    && py >= 0
                    && (px as u32) < w
                    && (py as u32) < h
                    && matches(px as u32, py as u32)
            })
        }),
        None => (0..h).any(|y| (0..w).any(|x| matches(x, y))),
    }
}

/// Resumes a paused run at full speed and waits for it to complete cleanly.
fn finish(sb: &Sandbox, session: viewer_proc::Session, run: Running) {
    session.pace(0.0).unwrap();
    session.resume().unwrap();
    drop(session);
    assert_success(&wait_output(run, 120));
    sb.assert_nothing_left();
}

fn screenshot(sb: &Sandbox, run: &str, view: &str, size: &str, file: &str) -> std::process::Output {
    sb.uavsim()
        .args(["view", run, "--screenshot"])
        .arg(sb.dir.join(file))
        .args(["--view", view, "--size", size])
        .output()
        .unwrap()
}

/// The viewer process of `uavsim view RUN` (which becomes `uavsim-viewer RUN`), not the
/// xvfb-run script around it.
fn viewer_process(run: &str) -> u32 {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        for pid in processes_with(&[run]) {
            if std::fs::read_to_string(format!("/proc/{pid}/comm"))
                .is_ok_and(|c| c.trim() == "uavsim-viewer")
            {
                return pid;
            }
        }
        assert!(Instant::now() < deadline, "no viewer process for {run}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `uavsim view ARGS` in a window under a virtual X server: the xvfb-run process and the
/// viewer's (found by `needle` in its command line), once the window stayed up `up_ms`.
fn open_window(
    sb: &Sandbox,
    args: &[&std::ffi::OsStr],
    needle: &str,
    up_ms: u64,
) -> (std::process::Child, u32) {
    let window = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_uavsim"))
        .arg("view")
        .args(args)
        .env(protocol::ipc::PREFIX_ENV, &sb.prefix)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("xvfb-run runs");
    let viewer = viewer_process(needle);
    std::thread::sleep(Duration::from_millis(up_ms));
    let alive =
        std::fs::read_to_string(format!("/proc/{viewer}/stat")).is_ok_and(|s| !s.contains(") Z"));
    if !alive {
        let out = window.wait_with_output().unwrap();
        panic!(
            "the window died on its own: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    (window, viewer)
}

/// Attaches to `run` as the viewer does, waiting for it to come up.
fn attach(sb: &Sandbox, run: &str) -> viewer_proc::Session {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match viewer_proc::Session::attach(&sb.prefix, run) {
            Ok(s) => return s,
            Err(e) if Instant::now() > deadline => panic!("cannot attach to {run}: {e}"),
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

fn a_top_screenshot_shows_each_uav_where_it_is_and_ground_elsewhere() {
    let sb = Sandbox::new("shot-top");
    let mission = sb.mission("k.ini", &known_state());
    let run = sb.spawn_run(&mission, "r", "shot-top", &[]);
    let session = attach(&sb, "shot-top");
    let out = screenshot(&sb, "shot-top", "top", "800x600", "top.png");
    assert_success(&out);
    let (w, h, pixels) = read_png(&sb.dir.join("top.png"));
    assert_eq!((w, h), (800, 600));

    // Where the viewer's own top camera puts each UAV, as the window would.
    let scene = viewer_proc::scene::Scene::new(&session.mission, session.working_dir.as_deref());
    let view = View::framing(ViewKind::Top, &scene);
    let agents = &session.mission.agents;
    for (slot, agent) in agents.iter().enumerate() {
        let at = |k: usize| {
            let p = agents[k].initial_pos_m;
            view.top.pixel_of(glam::DVec2::new(p[0], p[1]), w, h)
        };
        let (x, y) = at(slot);
        // The model is centred on the UAV: pixels of its colour lie within a few pixels...
        assert!(
            has_uav_pixel(&pixels, w, h, slot, Some((x, y, 4))),
            "no pixel of UAV {} near ({x:.0}, {y:.0})",
            agent.id
        );
        // ... and not where the next UAV is.
        let (ox, oy) = at((slot + 1) % agents.len());
        assert!(!has_uav_pixel(&pixels, w, h, slot, Some((ox, oy, 4))));
    }
    // Away from the UAVs: ground everywhere along the image's left and bottom edges.
    let ground = pixel(&pixels, w, 2, 2);
    for k in 0..50 {
        assert_eq!(pixel(&pixels, w, 2, k * 11), ground);
        assert_eq!(pixel(&pixels, w, k * 15, h - 3), ground);
    }
    finish(&sb, session, run);
}

/// Pixels of the wind arrow's blue in `pixels`.
fn wind_pixels(pixels: &[u8], w: u32, h: u32) -> usize {
    let mut n = 0;
    for y in 0..h {
        for x in 0..w {
            let [r, g, b] = pixel(pixels, w, x, y);
            if b > 200 && r < 90 && (90..150).contains(&g) {
                n += 1;
            }
        }
    }
    n
}

fn the_wind_is_drawn_as_an_arrow_and_calm_air_as_none() {
    let sb = Sandbox::new("shot-wind");
    let windy = format!("{}\n[Wind]\nspeed=6\ndirection=270\n", known_state());
    let calm = sb.mission("calm.ini", &known_state());
    let windy = sb.mission("windy.ini", &windy);
    let mut counts = Vec::new();
    for (mission, run) in [(&calm, "shot-calm"), (&windy, "shot-windy")] {
        let proc = sb.spawn_run(mission, run, run, &[]);
        let session = attach(&sb, run);
        let file = format!("{run}.png");
        assert_success(&screenshot(&sb, run, "top", "600x600", &file));
        let (w, h, pixels) = read_png(&sb.dir.join(&file));
        counts.push(wind_pixels(&pixels, w, h));
        finish(&sb, session, proc);
    }
    // A west wind of 6 m/s: a 12 m arrow, drawn in blue; calm air draws none.
    assert_eq!(counts[0], 0, "blue pixels in calm air");
    assert!(counts[1] > 20, "no wind arrow: {counts:?}");
}

fn the_3d_and_chase_views_are_not_blank_and_have_the_size_asked() {
    let sb = Sandbox::new("shot-3d");
    let mission = sb.mission("k.ini", &known_state());
    let run = sb.spawn_run(&mission, "r", "shot-3d", &[]);
    let session = attach(&sb, "shot-3d");
    for (view, size, file, seen) in [
        ("3d", "640x360", "3d.png", vec![0, 1, 2]),
        ("agent:2", "320x240", "chase.png", vec![1]),
    ] {
        let out = screenshot(&sb, "shot-3d", view, size, file);
        assert_success(&out);
        let (w, h, pixels) = read_png(&sb.dir.join(file));
        assert_eq!(format!("{w}x{h}"), size);
        // Sky above, ground below, and the UAVs in view.
        let sky = viewer_proc::render::SKY_COLOR.map(|c| (c * 255.0).round() as u8);
        assert_eq!(pixel(&pixels, w, w / 2, 1), sky, "{view}");
        assert_ne!(pixel(&pixels, w, w / 2, h - 2), sky, "{view}");
        for slot in seen {
            assert!(
                has_uav_pixel(&pixels, w, h, slot, None),
                "{view}: UAV in slot {slot} not drawn"
            );
        }
    }
    let out = screenshot(&sb, "shot-3d", "agent:99", "100x100", "none.png");
    assert_eq!(exit_code(out.status), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no UAV with id 99"));
    let out = screenshot(&sb, "no-such-run", "3d", "100x100", "none.png");
    assert_eq!(exit_code(out.status), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no simulation named 'no-such-run'"));
    let out = screenshot(&sb, "shot-3d", "3d", "100by100", "none.png");
    assert_eq!(exit_code(out.status), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--size"));
    finish(&sb, session, run);
}

fn viewers_coming_and_going_leave_the_results_byte_identical() {
    let sb = Sandbox::new("attach");
    // Paced so that viewers have time to come and go during the run.
    let text = hover_mission(3, 1.0, 12.0, "");
    let mission = sb.mission("h.ini", &text);
    assert_success(&sb.run(&mission, "alone", "att-a", 60));

    let run = sb.spawn_run(&mission, "watched", "att-b", &["--pace", "2"]);
    let _ = attach(&sb, "att-b");
    for k in 0..5 {
        let out = screenshot(
            &sb,
            "att-b",
            if k % 2 == 0 { "top" } else { "3d" },
            "160x120",
            &format!("s{k}.png"),
        );
        assert_success(&out);
    }
    // A window, killed with SIGKILL mid-run (under a virtual X server).
    let (mut window, viewer) = open_window(&sb, &["att-b".as_ref()], "att-b", 1500);
    signal(viewer, libc::SIGKILL);
    let _ = window.wait();
    let out = wait_output(run, 60);
    assert_success(&out);
    assert_eq!(sb.summary("watched")["end"], "completed");
    assert_identical_results(&sb.out("alone"), &sb.out("watched"), &RUN_FILES);
    sb.assert_nothing_left();
}

fn the_viewers_control_path_pauses_steps_kills_and_flies_by_hand() {
    use protocol::control::ManualMode;
    let sb = Sandbox::new("vctl");
    let text = hover_mission(3, 1.0, 60.0, "autoStart=false\n");
    let mission = sb.mission("h.ini", &text);
    let run = sb.spawn_run(&mission, "r", "vctl", &["--pace", "1"]);
    let session = attach(&sb, "vctl");
    assert!(
        session.status().unwrap().paused,
        "autoStart=false starts paused"
    );
    let tick = |s: &viewer_proc::Session| s.status().unwrap().tick;
    assert_eq!(tick(&session), 0);
    session.step(40).unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while tick(&session) < 40 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(tick(&session), 40, "step 40 steps exactly 40 ticks");
    session.resume().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let paused_at = session.pause().unwrap().tick;
    assert!(paused_at > 40);
    std::thread::sleep(Duration::from_millis(400));
    assert_eq!(tick(&session), paused_at, "paused: the tick count stops");
    session.resume().unwrap();

    // Let the UAVs reach their hover at 1 m, then fly UAV 1 up by hand.
    std::thread::sleep(Duration::from_secs(3));
    let z = |s: &viewer_proc::Session, id: u32| {
        let snap = s.latest().unwrap();
        snap.bodies
            .iter()
            .find(|b| b.agent_id == id)
            .unwrap()
            .position_m[2]
    };
    let before = z(&session, 1);
    assert!((before - 1.0).abs() < 0.3, "hovering at {before}");
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(1000) {
        session
            .manual(1, ManualMode::Attitude, [0.0, 0.0, 0.0, 0.6])
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = session.status().unwrap();
    assert!(status.agents[0].manual, "{:?}", status.agents[0]);
    assert_eq!(status.agents[0].mode, Some(1), "attitude mode");
    session.manual(1, ManualMode::Release, [0.0; 4]).unwrap();
    let up = z(&session, 1);
    assert!(up > before + 0.5, "flown up by hand: {before} -> {up}");
    assert!(
        (z(&session, 2) - 1.0).abs() < 0.3,
        "the others keep hovering"
    );
    assert!(!session.status().unwrap().agents[0].manual, "released");
    // Back with its behaviour, it returns to its altitude.
    std::thread::sleep(Duration::from_secs(8));
    let back = z(&session, 1);
    assert!(
        (back - 1.0).abs() < 0.3,
        "the behaviour brings it back: {up} -> {back}"
    );

    // A client that stops sending hands the UAV back after a second.
    session
        .manual(1, ManualMode::Attitude, [0.0, 0.0, 0.0, 0.45])
        .unwrap();
    assert!(session.status().unwrap().agents[0].manual);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        !session.status().unwrap().agents[0].manual,
        "the input lapsed"
    );
    assert!(
        session.manual(77, ManualMode::Manual, [0.0; 4]).is_err(),
        "no UAV 77"
    );

    session.kill(2).unwrap();
    assert!(session.kill(2).is_err(), "already dead");
    assert!(
        session.manual(2, ManualMode::Manual, [0.0; 4]).is_err(),
        "dead UAVs fly no more"
    );
    session.pace(0.0).unwrap();
    drop(session);
    let out = wait_output(run, 120);
    assert_success(&out);
    let summary = sb.summary("r");
    assert_eq!(agent(&summary, 2)["cause"], "manual");
    assert_eq!(agent(&summary, 1)["status"], "alive");
    sb.assert_nothing_left();
}

/// The share of pixels of two same-sized images that differ by more than `threshold` in
/// some channel.
fn differing_share(a: &[u8], b: &[u8], threshold: u8) -> f64 {
    assert_eq!(a.len(), b.len());
    let differ = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > threshold))
        .count();
    differ as f64 / (a.len() / 4) as f64
}

/// `uavsim view --replay RESULTS --at AT --screenshot FILE --view VIEW --size SIZE`.
fn replay_shot(
    sb: &Sandbox,
    results: &Path,
    at: &str,
    view: &str,
    size: &str,
    file: &Path,
) -> std::process::Output {
    sb.uavsim()
        .arg("view")
        .arg("--replay")
        .arg(results)
        .args(["--at", at, "--screenshot"])
        .arg(file)
        .args(["--view", view, "--size", size])
        .output()
        .unwrap()
}

fn a_replayed_sample_looks_as_the_live_run_did_at_its_tick() {
    let sb = Sandbox::new("replay");
    // Three UAVs climbing to their hover, seen at 1.0 s: in the air, tilted a little.
    let mission = sb.mission("k.ini", &known_state());
    let run = sb.spawn_run(&mission, "r", "replay", &[]);
    let session = attach(&sb, "replay");
    session.step(400).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    while session.status().unwrap().tick < 400 {
        assert!(Instant::now() < deadline, "the run never reached tick 400");
        std::thread::sleep(Duration::from_millis(20));
    }
    let views = [
        ("top", "640x480"),
        ("3d", "640x480"),
        ("agent:2", "320x240"),
    ];
    for (view, size) in views {
        let file = format!("live-{}.png", view.replace(':', "-"));
        assert_success(&screenshot(&sb, "replay", view, size, &file));
    }
    finish(&sb, session, run);
    let results = sb.out("r");
    for (view, size) in views {
        let name = view.replace(':', "-");
        let file = sb.dir.join(format!("replay-{name}.png"));
        let out = replay_shot(&sb, &results, "1.0", view, size, &file);
        assert_success(&out);
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("at tick 400"),
            "{out:?}"
        );
        let (w, h, replayed) = read_png(&file);
        let (lw, lh, live) = read_png(&sb.dir.join(format!("live-{name}.png")));
        assert_eq!((w, h), (lw, lh));
        // The CSV keeps positions to 0.1 mm and angles to 0.01°: edges may move by a pixel.
        let share = differing_share(&replayed, &live, 24);
        assert!(
            share < 0.002,
            "{view}: {:.3} % of the pixels differ",
            share * 100.0
        );
        // Not a blank picture that would match anything.
        assert!(
            has_uav_pixel(&replayed, w, h, 1, None),
            "{view}: UAV 2 not drawn"
        );
    }
    // With areas, a base station and run.mcap: the coverage overlay comes from the log.
    let flock = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/flocking.ini");
    let run = sb.spawn_run(
        &flock,
        "f",
        "replay-f",
        &[
            "--set",
            "Global.autoStart=false",
            "--set",
            "Global.mcap=true",
            "--duration",
            "32",
        ],
    );
    let session = attach(&sb, "replay-f");
    // At 30 s the base station holds a good part of the area.
    session.step(12000).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while session.status().unwrap().tick < 12000 {
        assert!(
            Instant::now() < deadline,
            "the flock never reached tick 12000"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_success(&screenshot(&sb, "replay-f", "top", "640x480", "live-f.png"));
    finish(&sb, session, run);
    let replayed = sb.dir.join("replay-f.png");
    assert_success(&replay_shot(
        &sb,
        &sb.out("f"),
        "30",
        "top",
        "640x480",
        &replayed,
    ));
    let (_, _, replayed) = read_png(&replayed);
    let (_, _, live) = read_png(&sb.dir.join("live-f.png"));
    let share = differing_share(&replayed, &live, 24);
    assert!(
        share < 0.002,
        "flocking: {:.3} % of the pixels differ",
        share * 100.0
    );
    // Without the log: the same picture but for the cells.
    std::fs::remove_file(sb.out("f").join("run.mcap")).unwrap();
    let bare = sb.dir.join("replay-bare.png");
    assert_success(&replay_shot(
        &sb,
        &sb.out("f"),
        "30",
        "top",
        "640x480",
        &bare,
    ));
    let (_, _, bare) = read_png(&bare);
    assert!(
        differing_share(&bare, &live, 24) > 0.01,
        "the overlay was not drawn from the log"
    );

    // Bad requests: no such folder, a time outside the run, a run name with --replay.
    for (args, says) in [
        (
            vec!["--replay", "/nonexistent/r"],
            "--replay: cannot read /nonexistent/r/mission.json",
        ),
        (
            vec!["--replay", results.to_str().unwrap(), "--at", "99"],
            "--at: expected seconds from 0 to 5",
        ),
        (
            vec!["--replay", results.to_str().unwrap(), "--at", "-1"],
            "--at: expected seconds from 0 to 5",
        ),
    ] {
        let out = sb
            .uavsim()
            .arg("view")
            .args(&args)
            .args(["--screenshot", "/tmp/never.png"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(says),
            "{args:?}: {out:?}"
        );
    }
    let out = sb
        .uavsim()
        .args(["view", "somerun", "--replay"])
        .arg(&results)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

fn a_replay_window_plays_and_closes_on_a_signal() {
    let sb = Sandbox::new("replay-window");
    let mission = sb.mission("h.ini", &hover_mission(2, 1.0, 3.0, ""));
    assert_success(&sb.run(&mission, "r", "replay-w", 60));
    let results = sb.out("r");
    let args = ["--replay".as_ref(), results.as_os_str()];
    let (mut window, viewer) = open_window(&sb, &args, results.to_str().unwrap(), 2000);
    signal(viewer, libc::SIGTERM);
    let status = window.wait().unwrap();
    assert!(status.success(), "{status:?}");
}

fn main() {
    optional::main(&[
        Test {
            name: "a_replay_window_plays_and_closes_on_a_signal",
            needs: &[Need::ViewerExe, Need::Adapter, Need::Xvfb],
            run: a_replay_window_plays_and_closes_on_a_signal,
        },
        Test {
            name: "a_replayed_sample_looks_as_the_live_run_did_at_its_tick",
            needs: &[Need::ViewerExe, Need::Adapter],
            run: a_replayed_sample_looks_as_the_live_run_did_at_its_tick,
        },
        Test {
            name: "a_top_screenshot_shows_each_uav_where_it_is_and_ground_elsewhere",
            needs: &[Need::ViewerExe, Need::Adapter],
            run: a_top_screenshot_shows_each_uav_where_it_is_and_ground_elsewhere,
        },
        Test {
            name: "the_wind_is_drawn_as_an_arrow_and_calm_air_as_none",
            needs: &[Need::ViewerExe, Need::Adapter],
            run: the_wind_is_drawn_as_an_arrow_and_calm_air_as_none,
        },
        Test {
            name: "the_3d_and_chase_views_are_not_blank_and_have_the_size_asked",
            needs: &[Need::ViewerExe, Need::Adapter],
            run: the_3d_and_chase_views_are_not_blank_and_have_the_size_asked,
        },
        Test {
            name: "viewers_coming_and_going_leave_the_results_byte_identical",
            needs: &[Need::ViewerExe, Need::Adapter, Need::Xvfb],
            run: viewers_coming_and_going_leave_the_results_byte_identical,
        },
        Test {
            name: "the_viewers_control_path_pauses_steps_kills_and_flies_by_hand",
            needs: &[],
            run: the_viewers_control_path_pauses_steps_kills_and_flies_by_hand,
        },
    ])
}
