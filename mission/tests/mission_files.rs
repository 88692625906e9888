//! Mission files: the paper's Listing 1, the QSettings dialect, and every refusal.

#![allow(clippy::result_large_err)]

use mission::MissionError;
use model::mission::{BehaviourCatalog, Mission, ParamKind, ParamSpec, ParamValue};
use std::path::Path;

/// A catalog like the real one (agent_proc's), plus the paper's behaviour by name, so that
/// these tests exercise the reader alone.
struct Catalog;

const HOVER: &[ParamSpec] = &[ParamSpec {
    name: "altitude",
    kind: ParamKind::PositiveNumber,
    default: Some("1.0"),
    doc: "m",
}];
const WAYPOINTS: &[ParamSpec] = &[
    ParamSpec {
        name: "waypoints",
        kind: ParamKind::Points,
        default: None,
        doc: "points",
    },
    ParamSpec {
        name: "speed",
        kind: ParamKind::PositiveNumber,
        default: Some("1.0"),
        doc: "m/s",
    },
    ParamSpec {
        name: "loop",
        kind: ParamKind::Bool,
        default: Some("false"),
        doc: "flag",
    },
];

impl BehaviourCatalog for Catalog {
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]> {
        match name {
            "hover" => Some(HOVER),
            "waypoints" => Some(WAYPOINTS),
            "FullAgentWithBaseStation" => Some(&[]),
            _ => None,
        }
    }
    fn names(&self) -> Vec<&'static str> {
        vec!["hover", "waypoints", "FullAgentWithBaseStation"]
    }
}

fn parse(text: &str) -> Result<Mission, MissionError> {
    mission::parse(text, "m.ini", Path::new("."), &Catalog)
}

fn refusal(text: &str) -> String {
    parse(text).expect_err("should be refused").to_string()
}

const AGENTS: &str = "[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n";

fn with_global(global: &str) -> String {
    format!("[Global]\nmissionType=uav/hover\n{global}\n{AGENTS}")
}

#[test]
fn the_papers_listing_filled_in_parses() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/paper_listing1.ini");
    let m = mission::load(&path, &Catalog).unwrap();
    assert_eq!(m.mission_type, "uav/FullAgentWithBaseStation");
    assert!(!m.auto_start);
    assert_eq!(m.agents.len(), 10);
    assert_eq!(m.agents[0].id, 1);
    assert_eq!(m.agents[0].behaviour, "FullAgentWithBaseStation");
    assert_eq!(m.agents[1].initial_pos_m, [2.0, 2.0, 0.0]);
    assert_eq!(m.agents[9].id, 10);
    assert_eq!(m.areas.len(), 1);
    let area = &m.areas[0];
    assert_eq!(
        (area.id, area.center_m, area.size_m, area.heading_deg),
        (1, [50.0, 50.0], [80.0, 100.0], 60.0)
    );
}

#[test]
fn the_listing_exactly_as_printed_is_refused_naming_the_missing_entries() {
    let printed = "[Global]\nmissionType=uav/FullAgentWithBaseStation\nautoStart=false ; start simulation automatically\n\n\
        [UavAgents]\nsize=10 ; Total number of UAVs\n1\\agentId=1;\n1\\initialPos=@Point(0 0)\n1\\initialHeading=0\n\
        2\\agentId=2\n2\\initialPos=@Point(2 2)\n2\\initialHeading=0\n; ...\n";
    assert_eq!(
        refusal(printed),
        "m.ini:6: [UavAgents] size=10 but entries 3, 4, 5, 6, 7, 8, 9, 10 are missing: expected keys \
         such as 3\\agentId for each of 1..=10"
    );
}

#[test]
fn qt_arrays_values_and_comments() {
    let m = parse(
        "; a comment line\n[Global]\nmissionType=uav/hover ; trailing comment\nautoStart=true\nseed=9\nduration=2.5\n\
         model=iris\n\n[Behaviour]\naltitude=2\n\n[UavAgents]\nsize=2\n2\\agentId=20\n2\\initialPos=@PointF(1.5 -2)\n\
         2\\initialHeading=90\n2\\initialAltitude=0.5\n1\\agentId=10\n1\\initialPos=@Point(0 0)\n1\\altitude=3\n1\\model=crazyflie\n",
    )
    .unwrap();
    assert_eq!((m.seed, m.duration_s, m.auto_start), (9, 2.5, true));
    // Entries come in index order, not file order.
    assert_eq!(m.agents.iter().map(|a| a.id).collect::<Vec<_>>(), [10, 20]);
    assert_eq!(m.agents[1].initial_pos_m, [1.5, -2.0, 0.5]);
    assert_eq!(m.agents[1].initial_heading_deg, 90.0);
    assert_eq!(m.agents[1].model, "iris");
    assert_eq!(m.agents[0].model, "crazyflie");
    assert_eq!(m.agents[0].params["altitude"], ParamValue::Number(3.0));
    assert_eq!(m.agents[1].params["altitude"], ParamValue::Number(2.0));
    assert_eq!(m.agents[0].behaviour, "hover");
}

#[test]
fn defaults_are_filled_in() {
    let m = parse(&with_global("")).unwrap();
    assert_eq!(
        (m.seed, m.duration_s, m.watchdog_s, m.sample_interval_s),
        (1, 60.0, 2.0, 0.1)
    );
    assert!(m.auto_start);
    assert_eq!(m.agents[0].model, "crazyflie");
    assert_eq!(m.agents[0].params["altitude"], ParamValue::Number(1.0));
    assert_eq!(m.agents[0].initial_heading_deg, 0.0);
    assert!(m.areas.is_empty());
}

#[test]
fn behaviour_parameters_are_typed_and_checked() {
    let m = parse(
        "[Global]\nbehaviour=waypoints\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n\
         1\\waypoints=0 0 1, 2 0 1\n1\\loop=true\n",
    )
    .unwrap();
    assert_eq!(
        m.agents[0].params["waypoints"],
        ParamValue::Points(vec![[0.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
    );
    assert_eq!(m.agents[0].params["loop"], ParamValue::Bool(true));
    assert_eq!(m.agents[0].params["speed"], ParamValue::Number(1.0));
    assert_eq!(
        refusal(
            "[Global]\nbehaviour=waypoints\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n"
        ),
        "m.ini:5: [UavAgents] has no 1\\waypoints: expected points (required by behaviour 'waypoints'; or set it in [Behaviour])"
    );
    assert_eq!(
        refusal(
            "[Global]\nbehaviour=waypoints\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints=0 0\n"
        ),
        "m.ini:7: [UavAgents] 1\\waypoints: expected points 'x y z, x y z, ...' in metres, found '0 0' \
         (range: from -1000000 to 1000000 each)"
    );
    assert_eq!(
        refusal(&format!("{}1\\altitud=2\n", with_global(""))),
        "m.ini:8: [UavAgents] unknown key '1\\altitud': expected one of 1\\agentId, 1\\initialPos, \
         1\\initialHeading, 1\\initialAltitude, 1\\behaviour, 1\\model, 1\\faultPropeller, \
         1\\faultBattery, 1\\faultSoftware, 1\\faults, 1\\behaviourRate, 1\\sensors, 1\\host, 1\\altitude"
    );
    assert_eq!(
        refusal(&format!(
            "[Global]\nmissionType=uav/hover\n[Behaviour]\nspeed=2\n{AGENTS}"
        )),
        "m.ini:4: [Behaviour] unknown key 'speed': expected one of altitude"
    );
}

#[test]
fn a_missing_section_is_refused() {
    assert_eq!(
        refusal("[Global]\nmissionType=uav/hover\n"),
        "m.ini: missing section [UavAgents]: expected an array of UAVs: size=N, then 1\\agentId=..., \
         1\\initialPos=@Point(x y), ..."
    );
    assert!(refusal(AGENTS).starts_with("m.ini: missing section [Global]"));
    assert_eq!(
        refusal(&format!("{}\n[UavAgent]\nx=1\n", with_global(""))),
        "m.ini:9: unknown section [UavAgent]: expected one of [Global], [Behaviour], [UavAgents], [BaseStation], [World], [Obstacles], [AreasToExplore], [Wind], [Sensors], [Radio]"
    );
}

#[test]
fn a_bad_point_is_refused() {
    for bad in [
        "@Point(0,0)",
        "@Point(0)",
        "(0 0)",
        "@Point(a 0)",
        "@Size(1 2)",
    ] {
        let text = format!(
            "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos={bad}\n"
        );
        assert_eq!(
            refusal(&text),
            format!(
                "m.ini:6: [UavAgents] 1\\initialPos: expected @Point(x y) with two numbers in metres, found '{bad}' \
                 (range: from -1000000 to 1000000 each)"
            )
        );
    }
    let area = "[AreasToExplore]\nsize=1\n1\\areaId=1\n1\\rectCenter=@Point(0 0)\n1\\rectSize=@Size(0 5)\n";
    assert_eq!(
        refusal(&format!("{}{area}", with_global(""))),
        "m.ini:12: [AreasToExplore] 1\\rectSize: expected @Size(width height) with two positive numbers in metres, \
         found '@Size(0 5)' (range: above 0, up to 1000000 each)"
    );
}

#[test]
fn size_larger_or_smaller_than_the_entries_is_refused() {
    let text = "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=3\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n";
    assert!(refusal(text).starts_with("m.ini:4: [UavAgents] size=3 but entries 2, 3 are missing"));
    let text = format!("{AGENTS}2\\agentId=2\n");
    assert_eq!(
        refusal(&format!("[Global]\nmissionType=uav/hover\n{text}")),
        "m.ini:7: [UavAgents] 2\\agentId: entry 2 is outside 1..=1 (size=1)"
    );
    let text = "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=1\n1\\initialPos=@Point(0 0)\n";
    assert_eq!(
        refusal(text),
        "m.ini:5: [UavAgents] has no 1\\agentId: expected the agent's id (a whole number)"
    );
    let text = "[Global]\nmissionType=uav/hover\n[UavAgents]\n1\\agentId=1\n";
    assert_eq!(
        refusal(text),
        "m.ini:3: [UavAgents] has no size: expected the number of entries (size=N)"
    );
}

#[test]
fn a_duplicate_agent_id_is_refused() {
    let text = "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=2\n1\\agentId=5\n1\\initialPos=@Point(0 0)\n\
         2\\agentId=5\n2\\initialPos=@Point(1 0)\n".to_string();
    assert_eq!(
        refusal(&text),
        "m.ini:7: [UavAgents] 2\\agentId: id 5 is already used on line 5"
    );
}

#[test]
fn non_numeric_and_out_of_range_values_are_refused() {
    assert_eq!(
        refusal(&with_global("seed=abc")),
        "m.ini:3: [Global] seed: expected a whole number, found 'abc' (range: from 0 to 18446744073709551615)"
    );
    assert_eq!(
        refusal(&with_global("duration=-5")),
        "m.ini:3: [Global] duration: expected a positive number of seconds, found '-5' (range: above 0, up to 1000000)"
    );
    assert_eq!(
        refusal(&with_global("autoStart=maybe")),
        "m.ini:3: [Global] autoStart: expected true or false, found 'maybe'"
    );
    assert_eq!(
        refusal(&format!(
            "[Global]\nmissionType=uav/hover\n{AGENTS}1\\initialHeading=north\n"
        )),
        "m.ini:7: [UavAgents] 1\\initialHeading: expected a heading in degrees, found 'north' (range: from -360 to 360)"
    );
    assert_eq!(
        refusal(&with_global("watchdog=0")),
        "m.ini:3: [Global] watchdog: expected a positive number of seconds, found '0' (range: above 0, up to 3600)"
    );
    assert!(refusal(&with_global("sampleInterval=0.001")).contains("from 0.0025 to 1000000"));
    assert!(
        refusal(&with_global("colour=red")).starts_with("m.ini:3: [Global] unknown key 'colour'")
    );
    assert_eq!(
        refusal(&with_global("seed=1\nseed=2")),
        "m.ini:4: [Global] seed is already set on line 3"
    );
}

#[test]
fn unknown_models_and_behaviours_are_refused() {
    assert_eq!(
        refusal(&with_global("model=bumblebee")),
        "m.ini:3: [Global] model: unknown model 'bumblebee': expected one of crazyflie, iris"
    );
    assert_eq!(
        refusal(&format!(
            "[Global]\nmissionType=uav/hover\n{AGENTS}1\\model=x500\n"
        )),
        "m.ini:7: [UavAgents] 1\\model: unknown model 'x500': expected one of crazyflie, iris"
    );
    assert_eq!(
        refusal(&format!("[Global]\nmissionType=uav/Flocking\n{AGENTS}")),
        "m.ini:2: [Global] missionType: unknown behaviour 'Flocking': expected one of hover, waypoints, \
         FullAgentWithBaseStation, or the path of an agent executable (containing '/')"
    );
    assert!(
        refusal(&format!("[Global]\n{AGENTS}"))
            .starts_with("m.ini:4: [UavAgents] has no 1\\behaviour")
    );
    let missing = refusal(&format!(
        "[Global]\nmissionType=uav/hover\n{AGENTS}1\\behaviour=./no/such/agent\n"
    ));
    assert!(
        missing.starts_with(
            "m.ini:7: [UavAgents] 1\\behaviour: agent executable './no/such/agent' cannot be read"
        ),
        "{missing}"
    );
    let not_exe = refusal(&format!(
        "[Global]\nmissionType=uav/hover\n{AGENTS}1\\behaviour=./Cargo.toml\n"
    ));
    assert!(not_exe.ends_with("is not executable"), "{not_exe}");
}

#[test]
fn a_missing_file_is_refused_with_its_name() {
    let err = mission::load(Path::new("/no/such/mission.ini"), &Catalog)
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "/no/such/mission.ini: cannot read the mission file: No such file or directory (os error 2)"
    );
}

#[test]
fn broken_ini_is_refused_with_its_line() {
    let err = refusal("[Global]\nmissionType=uav/hover\n[UavAgents\nsize=1\n");
    assert!(err.starts_with("m.ini:3: not a valid INI line"), "{err}");
}

#[test]
fn radio_keys_and_their_defaults() {
    let m = parse(&with_global("")).unwrap();
    assert_eq!(m.radio, model::mission::RadioParams::default());
    assert!(m.radio.enabled);
    let m = parse(&with_global(
        "radio=false\nshortRange=12.5\nshortLatency=0.02\nshortLoss=0.1\nlongLatency=0.2\nlongLoss=1\nmaxFrameSize=64\nmaxFramesPerTick=2",
    ))
    .unwrap();
    let r = m.radio;
    assert!(!r.enabled);
    assert_eq!(
        (r.short_range_m, r.short_latency_s, r.short_loss),
        (12.5, 0.02, 0.1)
    );
    assert_eq!(
        (
            r.long_latency_s,
            r.long_loss,
            r.max_frame_bytes,
            r.max_frames_per_tick
        ),
        (0.2, 1.0, 64, 2)
    );
    assert_eq!(model::mission::RadioParams::latency_ticks(0.02), 8);
    assert_eq!(model::mission::RadioParams::latency_ticks(0.0), 1);
    assert_eq!(
        refusal(&with_global("shortLoss=1.5")),
        "m.ini:3: [Global] shortLoss: expected a probability, found '1.5' (range: from 0 to 1)"
    );
    assert!(refusal(&with_global("shortRange=0")).contains(
        "expected a positive number of metres, found '0' (range: above 0, up to 1000000)"
    ));
    assert!(
        refusal(&with_global("longLatency=-1"))
            .contains("expected a latency in seconds, found '-1' (range: from 0 to 3600)")
    );
    assert!(
        refusal(&with_global("maxFramesPerTick=0"))
            .contains("a whole number of frames, found '0' (range: from 1 to 1024)")
    );
    assert!(refusal(&with_global("radio=maybe")).contains("expected true or false"));
}

#[test]
fn the_base_station_section() {
    let base = "[BaseStation]\nagentId=100\nposition=@Point(-5 3)\nheight=2\nbehaviour=hover\n";
    let m = parse(&format!("{}\n{base}", with_global(""))).unwrap();
    let b = m.base_station.unwrap();
    assert_eq!(
        (b.id, b.position_m, b.behaviour.as_str()),
        (100, [-5.0, 3.0, 2.0], "hover")
    );
    assert_eq!(b.as_agent().model, model::mission::BASE_STATION_MODEL);
    assert!(parse(&with_global("")).unwrap().base_station.is_none());
    assert_eq!(
        refusal(&format!(
            "{}\n[BaseStation]\nagentId=1\nposition=@Point(0 0)\n",
            with_global("")
        )),
        "m.ini:10: [BaseStation] agentId: id 1 is already used on line 6"
    );
    assert_eq!(
        refusal(&format!("{}\n[BaseStation]\nagentId=7\n", with_global(""))),
        "m.ini:9: [BaseStation] has no position: expected the base station's position @Point(x y) in metres"
    );
    assert!(
        refusal(&format!(
            "{}\n[BaseStation]\nposition=@Point(0 0)\nbehaviour=hover\nwhatever=1\n",
            with_global("")
        ))
        .contains("[BaseStation] unknown key 'whatever'")
    );
}

/// A catalog with role restrictions, as agent_proc's has.
struct RoleCatalog;

impl BehaviourCatalog for RoleCatalog {
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]> {
        Catalog
            .params_of(name)
            .or((name == "logger").then_some(&[][..]))
    }
    fn names(&self) -> Vec<&'static str> {
        vec!["hover", "logger"]
    }
    fn runs_on(&self, name: &str) -> model::mission::RunsOn {
        match name {
            "logger" => model::mission::RunsOn::BaseStation,
            _ => model::mission::RunsOn::Uav,
        }
    }
}

#[test]
fn behaviours_run_only_where_they_can() {
    let roles = |text: &str| mission::parse(text, "m.ini", Path::new("."), &RoleCatalog);
    let ok = format!("{}\n[BaseStation]\nposition=@Point(0 0)\n", with_global(""));
    let m = roles(&ok).unwrap();
    assert_eq!(
        m.base_station.unwrap().behaviour,
        "logger",
        "the default base-station behaviour"
    );
    let err = roles(&format!(
        "{}\n[BaseStation]\nposition=@Point(0 0)\nbehaviour=hover\n",
        with_global("")
    ))
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "m.ini:11: [BaseStation] behaviour 'hover' runs only on UAVs"
    );
    let err = roles(&format!("{}1\\behaviour=logger\n", with_global(""))).unwrap_err();
    assert_eq!(
        err.to_string(),
        "m.ini:8: [UavAgents] behaviour 'logger' runs only on the base station"
    );
}

#[test]
fn optional_parameters_without_a_default_stay_absent() {
    struct Optional;
    const SPECS: &[ParamSpec] = &[ParamSpec {
        name: "route",
        kind: ParamKind::Points,
        default: Some(""),
        doc: "points",
    }];
    impl BehaviourCatalog for Optional {
        fn params_of(&self, _: &str) -> Option<&'static [ParamSpec]> {
            Some(SPECS)
        }
        fn names(&self) -> Vec<&'static str> {
            vec!["x"]
        }
    }
    let m = mission::parse(
        &format!("[Global]\nbehaviour=x\n{AGENTS}"),
        "m.ini",
        Path::new("."),
        &Optional,
    )
    .unwrap();
    assert!(m.agents[0].params.is_empty());
    let m = mission::parse(
        &format!("[Global]\nbehaviour=x\n{AGENTS}1\\route=1 2 3\n"),
        "m.ini",
        Path::new("."),
        &Optional,
    )
    .unwrap();
    assert_eq!(
        m.agents[0].params["route"],
        ParamValue::Points(vec![[1.0, 2.0, 3.0]])
    );
}

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

#[test]
fn world_obstacles_and_their_refusals() {
    let m = parse(&with_global("")).unwrap();
    assert_eq!(m.world, model::mission::WorldSpec::default());
    let text = format!(
        "{}\n[World]\nterrain={a}/terrain.obj\ncrashSpeed=3\ncrashTilt=45\nuavModel={a}/quad.obj\n\n[Obstacles]\nsize=2\n1\\model={a}/tower.obj\n\
         1\\position=@Point(10 5)\n2\\model={a}/wall.obj\n2\\position=@Point(0 -3)\n2\\heading=90\n2\\scale=0.5\n2\\elevation=1\n",
        with_global(""),
        a = assets().display()
    );
    let m = parse(&text).unwrap();
    assert!(m.world.terrain.as_ref().unwrap().ends_with("terrain.obj"));
    assert!(m.world.uav_model.as_ref().unwrap().ends_with("quad.obj"));
    assert_eq!(
        (m.world.crash_speed_m_s, m.world.crash_tilt_deg),
        (3.0, 45.0)
    );
    assert_eq!(m.world.obstacles.len(), 2);
    let wall = &m.world.obstacles[1];
    assert_eq!(
        (wall.id, wall.position_m, wall.heading_deg, wall.scale),
        (2, [0.0, -3.0, 1.0], 90.0, 0.5)
    );

    let missing = refusal(&format!(
        "{}\n[World]\nterrain=nowhere.obj\n",
        with_global("")
    ));
    assert!(
        missing.starts_with("m.ini:10: [World] terrain: the OBJ file 'nowhere.obj' cannot be read"),
        "{missing}"
    );
    let missing = refusal(&format!(
        "{}\n[World]\nuavModel=drone.obj\n",
        with_global("")
    ));
    assert!(
        missing.starts_with("m.ini:10: [World] uavModel: the OBJ file 'drone.obj' cannot be read"),
        "{missing}"
    );
    let broken = std::env::temp_dir().join(format!("uavsim-broken-{}.obj", std::process::id()));
    std::fs::write(&broken, "v 0 0 0\nv 1 0 x\nf 1 2 3\n").unwrap();
    let err = refusal(&format!(
        "{}\n[Obstacles]\nsize=1\n1\\model={}\n1\\position=@Point(0 0)\n",
        with_global(""),
        broken.display()
    ));
    std::fs::remove_file(&broken).unwrap();
    assert!(
        err.starts_with("m.ini:11: [Obstacles] 1\\model: the OBJ file")
            && err.contains("is not a valid OBJ file"),
        "{err}"
    );
    assert!(
        refusal(&format!("{}\n[World]\ncrashSpeed=-1\n", with_global(""))).contains(
            "crashSpeed: expected a positive speed in m/s, found '-1' (range: above 0, up to 1000)"
        )
    );
    assert!(
        refusal(&format!("{}\n[World]\nfloor=lava\n", with_global("")))
            .contains("[World] unknown key 'floor'")
    );
    let no_position = format!(
        "{}\n[Obstacles]\nsize=1\n1\\model={}/tower.obj\n",
        with_global(""),
        assets().display()
    );
    assert!(refusal(&no_position).contains("has no 1\\position"));
}

#[test]
fn fault_rates_and_schedules() {
    use model::mission::{FaultKind, ScheduledFault};
    let text = format!(
        "[Global]\nmissionType=uav/hover\nfaultPropeller=0.5\nfaultSoftware=2\nbatteryDrainFactor=20\n{AGENTS}\
         1\\faultPropeller=4\n1\\faults=propeller:2@12.5, battery@30, software@0\n"
    );
    let m = parse(&text).unwrap();
    let a = &m.agents[0];
    assert_eq!(
        (
            a.fault_rates.propeller_per_h,
            a.fault_rates.battery_per_h,
            a.fault_rates.software_per_h
        ),
        (4.0, 0.0, 2.0)
    );
    assert_eq!(m.faults.battery_drain_factor, 20.0);
    assert_eq!(
        a.scheduled_faults,
        vec![
            ScheduledFault {
                kind: FaultKind::Propeller,
                at_s: 12.5,
                motor: Some(2)
            },
            ScheduledFault {
                kind: FaultKind::Battery,
                at_s: 30.0,
                motor: None
            },
            ScheduledFault {
                kind: FaultKind::Software,
                at_s: 0.0,
                motor: None
            },
        ]
    );
    assert_eq!(
        refusal(&with_global("faultBattery=-1")),
        "m.ini:3: [Global] faultBattery: expected a rate per hour of flight, found '-1' (range: from 0 to 1000000)"
    );
    assert!(
        refusal(&format!(
            "[Global]\nmissionType=uav/hover\n{AGENTS}1\\faultSoftware=often\n"
        ))
        .contains("1\\faultSoftware: expected a rate")
    );
    for bad in [
        "rotor@3",
        "propeller:4@3",
        "battery@",
        "battery@-2",
        "software",
        "propeller:x@1",
    ] {
        let err = refusal(&format!(
            "[Global]\nmissionType=uav/hover\n{AGENTS}1\\faults={bad}\n"
        ));
        assert!(
            err.starts_with(
                "m.ini:7: [UavAgents] 1\\faults: expected faults as 'kind@seconds, ...'"
            ),
            "{bad}: {err}"
        );
    }
    assert!(
        refusal(&with_global("batteryDrainFactor=0.5"))
            .contains("a factor, found '0.5' (range: from 1 to 1000000)")
    );
}

#[test]
fn behaviour_rates_divide_400_by_a_whole_number() {
    let m = parse(&with_global("behaviourRate=50")).unwrap();
    assert_eq!(m.agents[0].behaviour_period_ticks, 8);
    let m = parse(&format!(
        "{}1\\behaviourRate=0.1\n",
        with_global("behaviourRate=100")
    ))
    .unwrap();
    assert_eq!(m.agents[0].behaviour_period_ticks, 4000);
    let m = parse(&with_global("")).unwrap();
    assert_eq!(m.agents[0].behaviour_period_ticks, 1);
    // The default leaves the resolved mission as it was: no key in mission.json.
    let json = serde_json::to_string(&m).unwrap();
    assert!(!json.contains("behaviour_period_ticks") && !json.contains("\"python\""));
    for bad in ["300", "0", "400.5", "0.05", "x", "-50", "nan"] {
        let err = refusal(&with_global(&format!("behaviourRate={bad}")));
        assert!(
            err.starts_with("m.ini:3: [Global] behaviourRate: expected a rate in Hz that divides 400 by a whole number")
                && err.ends_with("(range: from 0.1 to 400)"),
            "{bad}: {err}"
        );
    }
}

#[test]
fn python_behaviours_are_files_and_the_interpreter_a_key() {
    let dir = std::env::temp_dir().join(format!("uavsim-mission-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("b.py"), "import uavsim\n").unwrap();
    let text = "[Global]\nbehaviour=b.py\npython=/opt/py/bin/python3\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\gain=2\n";
    let m = mission::parse(text, "m.ini", &dir, &Catalog).unwrap();
    assert!(m.agents[0].is_python());
    assert_eq!(m.python.as_deref(), Some("/opt/py/bin/python3"));
    assert_eq!(m.agents[0].params["gain"], ParamValue::Number(2.0));
    let err = mission::parse(&text.replace("b.py", "nope.py"), "m.ini", &dir, &Catalog)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("m.ini:2: [Global] behaviour: Python behaviour '")
            && err.contains("nope.py' cannot be read"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_wind_section_and_its_refusals() {
    use model::wind::{Gust, Shear, Turbulence};
    let wind = |lines: &str| {
        format!("[Global]\nmissionType=uav/hover\nduration=60\n{AGENTS}\n[Wind]\n{lines}\n")
    };
    // No section: calm air, and nothing about wind in the resolved mission.
    let calm = parse(&with_global("")).unwrap();
    assert!(calm.wind.is_none());
    assert!(!serde_json::to_string(&calm).unwrap().contains("wind"));
    let m = parse(&wind(
        "speed=5\ndirection=270\nshear=power\nturbulence=moderate\ngusts=10 2 4, 30 4 6 180",
    ))
    .unwrap();
    let w = m.wind.unwrap();
    assert_eq!(
        (w.speed_m_s, w.from_deg, w.reference_height_m),
        (5.0, 270.0, 10.0)
    );
    assert_eq!(
        w.shear,
        Shear::PowerLaw {
            exponent: 1.0 / 7.0
        }
    );
    assert_eq!(w.turbulence, Turbulence::Moderate);
    assert_eq!(
        w.gusts,
        vec![
            Gust {
                start_s: 10.0,
                duration_s: 2.0,
                amplitude_m_s: 4.0,
                from_deg: 270.0
            },
            Gust {
                start_s: 30.0,
                duration_s: 4.0,
                amplitude_m_s: 6.0,
                from_deg: 180.0
            },
        ]
    );
    let m = parse(&wind("turbulence=1.5\nshear=linear\nshearGradient=0.2")).unwrap();
    let w = m.wind.unwrap();
    assert_eq!(w.turbulence, Turbulence::Sigma { sigma_m_s: 1.5 });
    assert_eq!(
        w.shear,
        Shear::Linear {
            gradient_per_s: 0.2
        }
    );
    // The line of [Wind]'s first key: Global 3 lines, agents 4, a blank, the header.
    let line = 10;
    assert_eq!(
        refusal(&wind("direction=west")),
        format!(
            "m.ini:{line}: [Wind] direction: expected the direction the wind blows from, in degrees clockwise from north, found 'west' (range: from -360 to 360)"
        )
    );
    assert_eq!(
        refusal(&wind("turbulence=strong")),
        format!(
            "m.ini:{line}: [Wind] turbulence: expected none, light, moderate, severe or a standard deviation in m/s, found 'strong' (range: from 0 to 20)"
        )
    );
    let e = refusal(&wind("gusts=58 4 3"));
    assert!(
        e.starts_with(&format!("m.ini:{line}: [Wind] gusts: expected gusts as"))
            && e.contains("from 0 to 60 s"),
        "{e}"
    );
    assert!(refusal(&wind("gusts=10 0 3")).contains("lasting above 0 s"));
    assert!(refusal(&wind("gusts=10 2")).contains("[Wind] gusts"));
    assert!(refusal(&wind("speed=-1")).contains("(range: from 0 to 100)"));
    assert_eq!(
        refusal(&wind("shearExponent=0.2")),
        format!(
            "m.ini:{line}: [Wind] shearExponent: expected no shearExponent unless shear=power, found '0.2'"
        )
    );
    assert!(refusal(&wind("shear=log")).contains("expected none, power or linear"));
    assert!(refusal(&wind("gust=1 2 3")).contains("[Wind] unknown key 'gust'"));
}

#[test]
fn the_sensors_section_presets_figures_and_per_uav_presets() {
    use model::sensors::SensorSpec;
    let text = |sensors: &str, uav: &str| {
        format!(
            "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=2\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n{uav}\
             2\\agentId=2\n2\\initialPos=@Point(4 0)\n[Sensors]\n{sensors}\n"
        )
    };
    // Ideal: no sensors anywhere, nothing in the resolved mission.
    let m = parse(&with_global("")).unwrap();
    assert!(m.agents.iter().all(|a| a.sensors.is_none()));
    assert!(!serde_json::to_string(&m).unwrap().contains("sensors"));
    assert!(
        parse(&text("preset=ideal", "")).unwrap().agents[0]
            .sensors
            .is_none()
    );
    // A preset with a figure replaced; a UAV with its own preset keeps that preset's figures.
    let m = parse(&text(
        "preset=gps\npositionNoise=0.5\nheadingNoise=3",
        "1\\sensors=mocap\n",
    ))
    .unwrap();
    assert_eq!(m.agents[0].sensors, Some(SensorSpec::mocap()));
    let gps = m.agents[1].sensors.clone().unwrap();
    assert_eq!(gps.position.noise_m, 0.5);
    assert!((gps.heading.noise_rad - 3f64.to_radians()).abs() < 1e-12);
    assert_eq!(gps.imu, SensorSpec::gps().imu);
    let m = parse(&text("", "1\\sensors=gps\n")).unwrap();
    assert_eq!(m.agents[0].sensors, Some(SensorSpec::gps()));
    assert!(m.agents[1].sensors.is_none());
    // Refusals: an unknown preset, figures without a preset, a negative noise density.
    assert_eq!(
        refusal(&text("preset=lidar", "")),
        "m.ini:10: [Sensors] preset: expected a sensor preset: one of ideal, mocap, gps, found 'lidar'"
    );
    assert!(
        refusal(&text("", "1\\sensors=sonar\n"))
            .contains("[UavAgents] 1\\sensors: expected a sensor preset")
    );
    assert!(refusal(&text("positionNoise=1", "")).contains("a [Sensors] preset other than ideal"));
    assert_eq!(
        refusal(&text("preset=mocap\ngyroNoiseDensity=-0.1", "")),
        "m.ini:11: [Sensors] gyroNoiseDensity: expected a noise density in rad/s/√Hz, found '-0.1' (range: from 0 to 10)"
    );
    assert!(
        refusal(&text("preset=gps\nlidarRate=3", "")).contains("[Sensors] unknown key 'lidarRate'")
    );
}

#[test]
fn control_rates_and_the_behaviour_rates_they_allow() {
    let m = parse(&with_global("controlRate=100")).unwrap();
    assert_eq!(m.control_period_ticks, 4);
    // A behaviour steps at every barrier unless it says otherwise.
    assert_eq!(m.agents[0].behaviour_period_ticks, 4);
    let m = parse(&with_global("controlRate=100\nbehaviourRate=25")).unwrap();
    assert_eq!(m.agents[0].behaviour_period_ticks, 16);
    let m = parse(&with_global("")).unwrap();
    assert_eq!(m.control_period_ticks, 1);
    assert!(
        !serde_json::to_string(&m)
            .unwrap()
            .contains("control_period_ticks")
    );
    for bad in ["300", "0", "25", "400.5", "x"] {
        assert_eq!(
            refusal(&with_global(&format!("controlRate={bad}"))),
            format!(
                "m.ini:3: [Global] controlRate: expected a control rate in Hz, found '{bad}' (range: one of 400, 200, 100, 50)"
            )
        );
    }
    let err = refusal(&with_global("controlRate=50\nbehaviourRate=80"));
    assert!(
        err.starts_with("m.ini:4: [Global] behaviourRate: expected a rate in Hz that divides controlRate (50 Hz)"),
        "{err}"
    );
    let err = refusal(&format!(
        "{}1\\behaviourRate=200\n",
        with_global("controlRate=100")
    ));
    assert!(
        err.contains(
            "[UavAgents] 1\\behaviourRate: expected a rate in Hz that divides controlRate (100 Hz)"
        ),
        "{err}"
    );
}

#[test]
fn sensors_other_than_ideal_fly_at_every_control_rate() {
    let text = format!("{AGENTS_TEXT}[Sensors]\npreset=mocap\n");
    let m = parse(&text).unwrap();
    assert_eq!(m.control_period_ticks, 4);
    assert!(m.agents[0].sensors.is_some());
}

const AGENTS_TEXT: &str = "[Global]\nmissionType=uav/hover\nduration=5\ncontrolRate=100\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n";

#[test]
fn hosts_place_uavs_in_blocks_and_an_own_host_wins() {
    let text = "[Global]\nmissionType=uav/hover\nhosts=world,b\n[UavAgents]\nsize=4\n\
                1\\agentId=1\n1\\initialPos=@Point(0 0)\n2\\agentId=2\n2\\initialPos=@Point(1 0)\n\
                3\\agentId=3\n3\\initialPos=@Point(2 0)\n3\\host=world\n\
                4\\agentId=4\n4\\initialPos=@Point(3 0)\n1\\host=c\n";
    let m = parse(text).unwrap();
    let placed: Vec<Option<&str>> = m.placement.iter().map(|p| p.as_deref()).collect();
    assert_eq!(placed, [Some("c"), None, None, Some("b")]);
    assert_eq!(m.hosts(), ["c", "b"]);
    // Placement is not part of what is simulated: mission.json never names a host.
    let json = serde_json::to_string(&m).unwrap();
    assert!(!json.contains("\"c\"") && !json.contains("placement"));
    assert!(parse(&with_global("")).unwrap().hosts().is_empty());
}

#[test]
fn host_names_are_checked_with_their_line() {
    assert_eq!(
        refusal(&with_global("hosts=b,b")),
        "m.ini:3: [Global] hosts: expected a list of distinct host names, found 'b,b'"
    );
    assert_eq!(
        refusal(&with_global("hosts=b,no dots.here")),
        "m.ini:3: [Global] hosts: expected a host name: 1 to 32 letters, digits, '-' or '_' \
         (`world` is the world's own host), found 'no dots.here'"
    );
    assert_eq!(
        refusal(&format!("{}1\\host={}\n", with_global(""), "h".repeat(33))),
        format!(
            "m.ini:8: [UavAgents] 1\\host: expected a host name: 1 to 32 letters, digits, '-' or \
             '_' (`world` is the world's own host), found '{}'",
            "h".repeat(33)
        )
    );
}

#[test]
fn the_radio_section_chooses_the_model_and_refuses_what_it_would_ignore() {
    use model::mission::PropagationModel;
    use model::phy::{ChannelPhy, LogDistanceParams, Modulation};
    let radio = |lines: &str| {
        format!("[Global]\nmissionType=uav/hover\nduration=60\n{AGENTS}\n[Radio]\n{lines}\n")
    };
    // No section, or disk: the paper's radio, and nothing new in mission.json.
    let disk = parse(&with_global("")).unwrap();
    assert_eq!(disk.radio.propagation, PropagationModel::Disk);
    let json = serde_json::to_string(&disk).unwrap();
    assert!(
        !json.contains("propagation") && !json.contains("swarm_metrics"),
        "{json}"
    );
    assert_eq!(
        parse(&radio("propagation=disk")).unwrap().radio.propagation,
        PropagationModel::Disk
    );
    // logDistance with its defaults, and a key of each kind.
    let m = parse(&radio("propagation=logDistance")).unwrap();
    assert_eq!(
        m.radio.propagation,
        PropagationModel::LogDistance(LogDistanceParams::default())
    );
    let m = parse(&radio(
        "propagation=logDistance\nlineOfSight=false\nshortTxPower=4\nlongModulation=bpsk\n\
         shortBitRate=unlimited\nlongQueue=2\nshortCarrierSense=false",
    ))
    .unwrap();
    let PropagationModel::LogDistance(p) = m.radio.propagation else {
        panic!("not logDistance");
    };
    assert!(!p.line_of_sight);
    assert_eq!(
        p.short,
        ChannelPhy {
            tx_power_dbm: 4.0,
            bit_rate_bps: None,
            carrier_sense: false,
            ..ChannelPhy::short_range()
        }
    );
    assert_eq!(
        p.long,
        ChannelPhy {
            modulation: Modulation::Bpsk,
            queue_frames: 2,
            ..ChannelPhy::long_range()
        }
    );
    assert!(serde_json::to_string(&m).unwrap().contains("logDistance"));
    // The line of [Radio]'s first key: Global 3 lines, agents 4, a blank, the header.
    let line = 10;
    assert_eq!(
        refusal(&radio("propagation=ray")),
        format!("m.ini:{line}: [Radio] propagation: expected disk or logDistance, found 'ray'")
    );
    assert_eq!(
        refusal(&radio("shortTxPower=4")),
        format!(
            "m.ini:{line}: [Radio] shortTxPower: expected no shortTxPower unless propagation=logDistance, found '4'"
        )
    );
    assert_eq!(
        refusal(&radio("propagation=logDistance\nlongModulation=qam")),
        format!(
            "m.ini:{}: [Radio] longModulation: expected oqpsk, bpsk or fsk, found 'qam'",
            line + 1
        )
    );
    assert_eq!(
        refusal(&radio("propagation=logDistance\nshortBitRate=fast")),
        format!(
            "m.ini:{}: [Radio] shortBitRate: expected a bit rate in bit/s, or unlimited, found 'fast' (range: from 100 to 10000000000)",
            line + 1
        )
    );
    assert_eq!(
        refusal(&radio("propagation=logDistance\nshortBackoffExponent=6")),
        format!(
            "m.ini:{}: [Radio] shortBackoffExponent: expected shortMaxBackoffExponent at least shortBackoffExponent (5 and 6 here), found '6'",
            line + 1
        )
    );
    assert!(refusal(&radio("propagation=logDistance\nmediumTxPower=1")).contains("unknown key"));
    // Swarm metrics: off by default; a safety distance alone is refused.
    let m = parse(&with_global("swarmMetrics=true\nsafetyDistance=2.5")).unwrap();
    assert_eq!(m.swarm_metrics.unwrap().safety_distance_m, 2.5);
    assert!(
        parse(&with_global("swarmMetrics=true"))
            .unwrap()
            .swarm_metrics
            .is_some()
    );
    assert!(
        refusal(&with_global("safetyDistance=2"))
            .contains("expected no safetyDistance unless swarmMetrics=true, found '2'")
    );
    // The MCAP log: off by default and then left out of mission.json; a boolean.
    let off = parse(&with_global("")).unwrap();
    assert!(!off.mcap);
    assert!(!serde_json::to_string(&off).unwrap().contains("mcap"));
    assert!(parse(&with_global("mcap=true")).unwrap().mcap);
    assert_eq!(
        refusal(&with_global("mcap=on")),
        "m.ini:3: [Global] mcap: expected true or false, found 'on'"
    );
}
