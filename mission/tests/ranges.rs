//! Every bounded number of a mission file: the bound itself is accepted, a value just past
//! it, NaN and infinity are refused naming the line, the key and the range; the ranges are
//! those docs/mission-files.md lists; arrays and coverage grids cannot be made huge.

#![allow(clippy::result_large_err)]

use mission::MissionError;
use model::mission::{BehaviourCatalog, Mission, ParamKind, ParamSpec};
use std::path::Path;
use std::time::{Duration, Instant};

/// One behaviour of each parameter kind that has a range.
struct Catalog;

const HOVER: &[ParamSpec] = &[ParamSpec {
    name: "altitude",
    kind: ParamKind::PositiveNumber,
    default: Some("1.0"),
    doc: "m",
}];
const TUNED: &[ParamSpec] = &[
    ParamSpec {
        name: "gain",
        kind: ParamKind::Number,
        default: Some("0"),
        doc: "a number",
    },
    ParamSpec {
        name: "route",
        kind: ParamKind::Points,
        default: Some(""),
        doc: "points",
    },
];

impl BehaviourCatalog for Catalog {
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]> {
        match name {
            "hover" => Some(HOVER),
            "tuned" => Some(TUNED),
            _ => None,
        }
    }
    fn names(&self) -> Vec<&'static str> {
        vec!["hover", "tuned"]
    }
}

fn parse(text: &str) -> Result<Mission, MissionError> {
    mission::parse(text, "m.ini", Path::new("."), &Catalog)
}

/// Stands for the value under test in a template.
const V: &str = "§";

const AGENTS: &str = "[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n";

/// A mission whose `[Global]` holds `line`.
fn global(line: &str) -> String {
    format!("[Global]\nmissionType=uav/hover\n{line}\n{AGENTS}")
}

/// A mission with `rest` after a valid `[Global]` and `[UavAgents]`.
fn after(rest: &str) -> String {
    format!("{}{rest}", global(""))
}

fn tower() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/tower.obj")
        .display()
        .to_string()
}

/// One bounded key: where it is written (a template with [`V`]), the key and section as a
/// refusal names them, values at the bounds, values just past them, and the range.
struct Case {
    template: String,
    section: &'static str,
    key: &'static str,
    accepted: &'static [&'static str],
    refused: &'static [&'static str],
    range: &'static str,
}

/// Shorthand for a [`Case`].
fn case(
    template: impl Into<String>,
    section: &'static str,
    key: &'static str,
    accepted: &'static [&'static str],
    refused: &'static [&'static str],
    range: &'static str,
) -> Case {
    Case {
        template: template.into(),
        section,
        key,
        accepted,
        refused,
        range,
    }
}

/// Every bounded key, each in one place it may be written.
fn cases() -> Vec<Case> {
    let g = |key: &str| global(&format!("{key}={V}"));
    let uav = |key: &str| after(&format!("1\\{key}={V}\n"));
    let base = |key: &str| {
        after(&format!(
            "\n[BaseStation]\nposition=@Point(0 0)\nbehaviour=hover\n{key}={V}\n"
        ))
    };
    let world = |key: &str| after(&format!("\n[World]\n{key}={V}\n"));
    let obstacle = |key: &str| {
        after(&format!(
            "\n[Obstacles]\nsize=1\n1\\model={}\n1\\position=@Point(0 0)\n1\\{key}={V}\n",
            tower()
        ))
    };
    let area = |center: &str, size: &str, heading: &str| {
        after(&format!(
            "\n[AreasToExplore]\nsize=1\n1\\areaId=1\n1\\rectCenter={center}\n1\\rectSize={size}\n\
             1\\rectHeading={heading}\n"
        ))
    };
    let wind = |key: &str| after(&format!("\n[Wind]\n{key}={V}\n"));
    let tuned = |line: &str| format!("[Global]\nbehaviour=tuned\n{AGENTS}{line}\n");
    const SECONDS_LONG: &str = "above 0, up to 1000000";
    const WALL: &str = "above 0, up to 3600";
    const INTERVAL: &str = "from 0.0025 to 1000000";
    const LATENCY: &str = "from 0 to 3600";
    const UNIT: &str = "from 0 to 1";
    const RATE: &str = "from 0 to 1000000";
    const EACH: &str = "from -1000000 to 1000000 each";
    const HEADING: &str = "from -360 to 360";
    const HEIGHT: &str = "from 0 to 1000000";
    const ID: &str = "from 0 to 4294967295";
    const POSITIVE: &str = "above 0, up to 1000000";
    let rate_bounds: (&[&str], &[&str]) = (&["0", "1000000"], &["-0.001", "1000000.5"]);
    let mut cases = vec![
        case(
            g("seed"),
            "Global",
            "seed",
            &["0", "18446744073709551615"],
            &["18446744073709551616", "-1", "1.5"],
            "from 0 to 18446744073709551615",
        ),
        case(
            g("duration"),
            "Global",
            "duration",
            &["0.0025", "1000000"],
            &["0", "1000000.01", "1e300"],
            SECONDS_LONG,
        ),
        case(
            g("watchdog"),
            "Global",
            "watchdog",
            &["0.001", "3600"],
            &["0", "3600.01", "1e300"],
            WALL,
        ),
        case(
            g("startupTimeout"),
            "Global",
            "startupTimeout",
            &["0.001", "3600"],
            &["0", "3600.01", "1e300"],
            WALL,
        ),
        case(
            g("agentMemoryLimit"),
            "Global",
            "agentMemoryLimit",
            &["16", "1048576"],
            &["15", "1048577", "0", "-1", "64.5", "1e3"],
            "from 16 to 1048576",
        ),
        case(
            g("sampleInterval"),
            "Global",
            "sampleInterval",
            &["0.0025", "1000000"],
            &["0.0024", "1000000.01"],
            INTERVAL,
        ),
        case(
            g("gravity"),
            "Global",
            "gravity",
            &["0", "100"],
            &["-0.01", "100.01"],
            "from 0 to 100",
        ),
        case(
            g("shortRange"),
            "Global",
            "shortRange",
            &["0.001", "1000000"],
            &["0", "1000000.5"],
            POSITIVE,
        ),
        case(
            g("shortLatency"),
            "Global",
            "shortLatency",
            &["0", "3600"],
            &["-0.001", "3600.01", "1e300"],
            LATENCY,
        ),
        case(
            g("longLatency"),
            "Global",
            "longLatency",
            &["0", "3600"],
            &["-0.001", "3600.01", "1e300"],
            LATENCY,
        ),
        case(
            g("shortLoss"),
            "Global",
            "shortLoss",
            &["0", "1"],
            &["-0.01", "1.01"],
            UNIT,
        ),
        case(
            g("longLoss"),
            "Global",
            "longLoss",
            &["0", "1"],
            &["-0.01", "1.01"],
            UNIT,
        ),
        case(
            g("maxFrameSize"),
            "Global",
            "maxFrameSize",
            &["1", "65536"],
            &["0", "65537", "1.5"],
            "from 1 to 65536",
        ),
        case(
            g("maxFramesPerTick"),
            "Global",
            "maxFramesPerTick",
            &["1", "1024"],
            &["0", "1025", "-1"],
            "from 1 to 1024",
        ),
        case(
            g("faultPropeller"),
            "Global",
            "faultPropeller",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            g("faultBattery"),
            "Global",
            "faultBattery",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            g("faultSoftware"),
            "Global",
            "faultSoftware",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            g("batteryDrainFactor"),
            "Global",
            "batteryDrainFactor",
            &["1", "1000000"],
            &["0.99", "1000000.5"],
            "from 1 to 1000000",
        ),
        case(
            wind("speed"),
            "Wind",
            "speed",
            &["0", "100"],
            &["-0.001", "100.5"],
            "from 0 to 100",
        ),
        case(
            wind("direction"),
            "Wind",
            "direction",
            &["-360", "360"],
            &["-360.5", "361", "west"],
            HEADING,
        ),
        case(
            wind("referenceHeight"),
            "Wind",
            "referenceHeight",
            &["0.001", "1000000"],
            &["0", "1000000.5"],
            POSITIVE,
        ),
        case(
            after(&format!("\n[Wind]\nshear=power\nshearExponent={V}\n")),
            "Wind",
            "shearExponent",
            &["0", "1"],
            &["-0.01", "1.01"],
            "from 0 to 1",
        ),
        case(
            after(&format!("\n[Wind]\nshear=linear\nshearGradient={V}\n")),
            "Wind",
            "shearGradient",
            &["-10", "10"],
            &["-10.5", "10.5"],
            "from -10 to 10",
        ),
        case(
            wind("turbulence"),
            "Wind",
            "turbulence",
            &["0", "20", "light", "moderate", "severe", "none"],
            &["-1", "20.5", "strong"],
            "from 0 to 20",
        ),
        case(
            g("failsafeDelay"),
            "Global",
            "failsafeDelay",
            &["0", "3600"],
            &["-0.001", "3600.01"],
            LATENCY,
        ),
        case(
            g("cameraFov"),
            "Global",
            "cameraFov",
            &["0.001", "179.999"],
            &["0", "180"],
            "above 0, below 180",
        ),
        case(
            g("cellSize"),
            "Global",
            "cellSize",
            &["0.01", "1000000"],
            &["0.0099", "1000000.5"],
            "from 0.01 to 1000000",
        ),
        case(
            g("pictureInterval"),
            "Global",
            "pictureInterval",
            &["0.0025", "1000000"],
            &["0.0024", "1000000.01"],
            INTERVAL,
        ),
        case(
            g("pictureMinAltitude"),
            "Global",
            "pictureMinAltitude",
            &["0", "1000000"],
            &["-0.01", "1000000.5"],
            HEIGHT,
        ),
        case(
            format!(
                "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=1\n1\\agentId={V}\n1\\initialPos=@Point(0 0)\n"
            ),
            "UavAgents",
            "1\\agentId",
            &["0", "4294967295"],
            &["4294967296", "-1"],
            ID,
        ),
        case(
            format!(
                "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos={V}\n"
            ),
            "UavAgents",
            "1\\initialPos",
            &["@Point(-1000000 1000000)"],
            &[
                "@Point(1000000.5 0)",
                "@Point(0 -1000000.5)",
                "@Point(nan 0)",
                "@Point(0 inf)",
            ],
            EACH,
        ),
        case(
            uav("initialHeading"),
            "UavAgents",
            "1\\initialHeading",
            &["-360", "360"],
            &["-360.01", "360.01"],
            HEADING,
        ),
        case(
            uav("initialAltitude"),
            "UavAgents",
            "1\\initialAltitude",
            &["0", "1000000"],
            &["-0.01", "1000000.5"],
            HEIGHT,
        ),
        case(
            uav("faultPropeller"),
            "UavAgents",
            "1\\faultPropeller",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            uav("faultBattery"),
            "UavAgents",
            "1\\faultBattery",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            uav("faultSoftware"),
            "UavAgents",
            "1\\faultSoftware",
            rate_bounds.0,
            rate_bounds.1,
            RATE,
        ),
        case(
            uav("faults"),
            "UavAgents",
            "1\\faults",
            &["battery@0", "propeller:3@1000000, software@0.5"],
            &[
                "battery@1000000.5",
                "battery@-1",
                "software@nan",
                "software@inf",
            ],
            "seconds from 0 to 1000000",
        ),
        case(
            uav("altitude"),
            "UavAgents",
            "1\\altitude",
            &["0.001", "1000000"],
            &["0", "1000000.5", "-1"],
            POSITIVE,
        ),
        case(
            format!("[Global]\nmissionType=uav/hover\n[Behaviour]\naltitude={V}\n{AGENTS}"),
            "Behaviour",
            "altitude",
            &["0.001", "1000000"],
            &["0", "1000000.5"],
            POSITIVE,
        ),
        case(
            tuned(&format!("1\\gain={V}")),
            "UavAgents",
            "1\\gain",
            &["-1000000", "1000000"],
            &["-1000000.5", "1000000.5"],
            "from -1000000 to 1000000",
        ),
        case(
            tuned(&format!("1\\route={V}")),
            "UavAgents",
            "1\\route",
            &["-1000000 0 1000000, 1 2 3"],
            &["0 0 1000000.5", "1 2 3, -1000000.5 0 0", "nan 0 0"],
            EACH,
        ),
        case(
            base("agentId"),
            "BaseStation",
            "agentId",
            &["0", "4294967295"],
            &["4294967296", "-1"],
            ID,
        ),
        case(
            after(&format!("\n[BaseStation]\nbehaviour=hover\nposition={V}\n")),
            "BaseStation",
            "position",
            &["@Point(1000000 -1000000)"],
            &["@Point(1000000.5 0)", "@Point(nan 0)"],
            EACH,
        ),
        case(
            base("height"),
            "BaseStation",
            "height",
            &["0", "1000000"],
            &["-0.01", "1000000.5"],
            HEIGHT,
        ),
        case(
            world("crashSpeed"),
            "World",
            "crashSpeed",
            &["0.001", "1000"],
            &["0", "1000.01"],
            "above 0, up to 1000",
        ),
        case(
            world("crashTilt"),
            "World",
            "crashTilt",
            &["0.001", "180"],
            &["0", "180.01"],
            "above 0, up to 180",
        ),
        case(
            after(&format!(
                "\n[Obstacles]\nsize=1\n1\\model={}\n1\\position={V}\n",
                tower()
            )),
            "Obstacles",
            "1\\position",
            &["@Point(-1000000 1000000)"],
            &["@Point(0 1000000.5)"],
            EACH,
        ),
        case(
            obstacle("elevation"),
            "Obstacles",
            "1\\elevation",
            &["-1000000", "1000000"],
            &["-1000000.5", "1000000.5"],
            "from -1000000 to 1000000",
        ),
        case(
            obstacle("heading"),
            "Obstacles",
            "1\\heading",
            &["-360", "360"],
            &["-360.01", "360.01"],
            HEADING,
        ),
        case(
            obstacle("scale"),
            "Obstacles",
            "1\\scale",
            &["0.001", "10000"],
            &["0", "10000.01"],
            "above 0, up to 10000",
        ),
        case(
            after(&format!(
                "\n[AreasToExplore]\nsize=1\n1\\areaId={V}\n1\\rectCenter=@Point(0 0)\n1\\rectSize=@Size(1 1)\n"
            )),
            "AreasToExplore",
            "1\\areaId",
            &["0", "4294967295"],
            &["4294967296"],
            ID,
        ),
        case(
            area(V, "@Size(1 1)", "0"),
            "AreasToExplore",
            "1\\rectCenter",
            &["@Point(-1000000 1000000)"],
            &["@Point(-1000000.5 0)"],
            EACH,
        ),
        case(
            area("@Point(0 0)", V, "0"),
            "AreasToExplore",
            "1\\rectSize",
            &["@Size(0.001 1000000)"],
            &["@Size(0 1)", "@Size(1 1000000.5)", "@Size(nan 1)"],
            "above 0, up to 1000000 each",
        ),
        case(
            area("@Point(0 0)", "@Size(1 1)", V),
            "AreasToExplore",
            "1\\rectHeading",
            &["-360", "360"],
            &["-360.01", "360.01"],
            HEADING,
        ),
        case(
            format!(
                "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize={V}\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n"
            ),
            "UavAgents",
            "size",
            &["1"],
            &["0", "10001", "100000000000", "-1"],
            "from 1 to 10000",
        ),
    ];
    // `[Sensors]`: each figure over the gps preset.
    const SENSORS: [(&str, &[&str], &[&str], &str); 19] = [
        (
            "gyroNoiseDensity",
            &["0", "10"],
            &["-0.001", "10.5"],
            "from 0 to 10",
        ),
        (
            "gyroBiasRandomWalk",
            &["0", "10"],
            &["-1e-6", "11"],
            "from 0 to 10",
        ),
        ("gyroBias", &["0", "10"], &["-0.1", "10.1"], "from 0 to 10"),
        (
            "gyroRange",
            &["0.001", "350"],
            &["0", "351"],
            "above 0, up to 350",
        ),
        (
            "accelNoiseDensity",
            &["0", "10"],
            &["-0.001"],
            "from 0 to 10",
        ),
        (
            "accelBiasRandomWalk",
            &["0", "10"],
            &["-0.001"],
            "from 0 to 10",
        ),
        (
            "accelBias",
            &["0", "100"],
            &["-0.1", "100.1"],
            "from 0 to 100",
        ),
        (
            "accelRange",
            &["0.001", "1000"],
            &["0", "1001"],
            "above 0, up to 1000",
        ),
        (
            "positionRate",
            &["0.001", "400"],
            &["0", "401"],
            "above 0, up to 400",
        ),
        (
            "positionLatency",
            &["0", "1"],
            &["-0.01", "1.01"],
            "from 0 to 1",
        ),
        (
            "positionNoise",
            &["0", "1000"],
            &["-0.01", "1000.5"],
            "from 0 to 1000",
        ),
        (
            "positionVerticalNoise",
            &["0", "1000"],
            &["-0.01"],
            "from 0 to 1000",
        ),
        (
            "positionCorrelationTime",
            &["0", "1000000"],
            &["-1"],
            "from 0 to 1000000",
        ),
        (
            "velocityNoise",
            &["0", "1000"],
            &["-0.01"],
            "from 0 to 1000",
        ),
        ("baroRate", &["0", "400"], &["-1", "401"], "from 0 to 400"),
        ("baroNoise", &["0", "1000"], &["-0.01"], "from 0 to 1000"),
        ("baroDrift", &["0", "10"], &["-0.01"], "from 0 to 10"),
        (
            "headingRate",
            &["0", "400"],
            &["-1", "401"],
            "from 0 to 400",
        ),
        (
            "headingNoise",
            &["0", "180"],
            &["-1", "181"],
            "from 0 to 180",
        ),
    ];
    let radio = |key: &str| after(&format!("\n[Radio]\npropagation=logDistance\n{key}={V}\n"));
    cases.push(case(
        global(&format!("swarmMetrics=true\nsafetyDistance={V}")),
        "Global",
        "safetyDistance",
        &["0.001", "1000000"],
        &["0", "-1", "1000000.5"],
        POSITIVE,
    ));
    /// Accepted values, refused values, the range.
    type Bounds = (
        &'static [&'static str],
        &'static [&'static str],
        &'static str,
    );
    const DBM: Bounds = (&["-200", "90"], &["-200.1", "90.1"], "from -200 to 90");
    const DB: Bounds = (&["0", "300"], &["-0.1", "300.1"], "from 0 to 300");
    const SLOT: Bounds = (&["0", "1"], &["-0.001", "1.001"], "from 0 to 1");
    const EXPONENT: Bounds = (&["0", "16"], &["17", "-1", "1.5"], "from 0 to 16");
    let radio_keys: [(&str, Bounds); 21] = [
        ("TxPower", DBM),
        (
            "ReferenceDistance",
            (
                &["0.001", "10000"],
                &["0", "10000.1"],
                "above 0, up to 10000",
            ),
        ),
        ("ReferenceLoss", DB),
        (
            "PathLossExponent",
            (&["1", "10"], &["0.99", "10.01"], "from 1 to 10"),
        ),
        (
            "Shadowing",
            (&["0", "30"], &["-0.1", "30.1"], "from 0 to 30"),
        ),
        (
            "ShadowingTime",
            (&["0.0025", "1000000"], &["0.0024", "1000000.1"], INTERVAL),
        ),
        ("Sensitivity", DBM),
        ("NoiseFloor", DBM),
        (
            "BitRate",
            (
                &["100", "10000000000"],
                &["99", "10000000001", "0"],
                "from 100 to 10000000000",
            ),
        ),
        (
            "Overhead",
            (&["0", "1024"], &["1025", "-1", "0.5"], "from 0 to 1024"),
        ),
        ("Queue", (&["0", "4096"], &["4097", "-1"], "from 0 to 4096")),
        ("BackoffSlot", SLOT),
        (
            "BackoffExponent",
            (&["0", "5"], &["17", "-1", "1.5"], "from 0 to 16"),
        ),
        ("MaxBackoffExponent", (&["3", "16"], EXPONENT.1, EXPONENT.2)),
        ("MaxBackoffs", (&["0", "64"], &["65", "-1"], "from 0 to 64")),
        ("CcaThreshold", DBM),
        (
            "ReadyJitter",
            (&["0", "0.0025"], &["-0.001", "0.0026"], "from 0 to 0.0025"),
        ),
        (
            "Bandwidth",
            (
                &["0.001", "10000000000"],
                &["0", "10000000001"],
                "above 0, up to 10000000000",
            ),
        ),
        ("Turnaround", SLOT),
        (
            "CaptureThreshold",
            (&["-30", "60"], &["-30.1", "60.1"], "from -30 to 60"),
        ),
        ("BlockedLoss", DB),
    ];
    for prefix in ["short", "long"] {
        for (key, (accepted, refused, range)) in radio_keys {
            let key: &'static str = Box::leak(format!("{prefix}{key}").into_boxed_str());
            cases.push(case(radio(key), "Radio", key, accepted, refused, range));
        }
    }
    for (key, accepted, refused, range) in SENSORS {
        cases.push(case(
            after(&format!("\n[Sensors]\npreset=gps\n{key}={V}\n")),
            "Sensors",
            key,
            accepted,
            refused,
            range,
        ));
    }
    cases
}

/// The 1-based line of `template` that holds the value.
fn value_line(template: &str) -> usize {
    template
        .lines()
        .position(|l| l.contains(V))
        .map(|i| i + 1)
        .expect("the template has a value")
}

#[test]
fn every_bound_is_accepted_and_every_value_past_it_refused_naming_line_key_and_range() {
    for c in cases() {
        let line = value_line(&c.template);
        for value in c.accepted {
            let text = c.template.replace(V, value);
            if let Err(e) = parse(&text) {
                panic!("{} = {value} should be accepted: {e}", c.key);
            }
        }
        let non_finite = ["nan", "NaN", "inf", "-inf", "infinity"];
        for value in c.refused.iter().chain(&non_finite) {
            let text = c.template.replace(V, value);
            let err = match parse(&text) {
                Ok(_) => panic!("{} = {value} should be refused", c.key),
                Err(e) => e.to_string(),
            };
            let head = format!("m.ini:{line}: [{}] {}: expected ", c.section, c.key);
            let tail = format!("found '{value}' (range: {})", c.range);
            assert!(
                err.starts_with(&head) && err.ends_with(&tail),
                "{} = {value}: expected '{head}...{tail}', got: {err}",
                c.key
            );
        }
    }
}

#[test]
fn the_documentation_lists_the_ranges_the_reader_enforces() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/mission-files.md"),
    )
    .expect("docs/mission-files.md");
    for c in cases() {
        // Parameters of the test's own behaviours, and `size`, are documented in prose.
        if ["altitude", "gain", "route", "size"]
            .iter()
            .any(|k| c.key.ends_with(k))
        {
            continue;
        }
        let key = format!("`{}`", c.key.replace("1\\", "i\\"));
        let cell = format!("| {} |", c.range);
        let documented = doc.lines().any(|row| {
            row.starts_with('|')
                && row.contains(&key)
                && (row.contains(&cell) || row.contains(&format!(", {} |", c.range)))
        });
        assert!(
            documented,
            "docs/mission-files.md: no row for {key} with range '{}'",
            c.range
        );
    }
    for prose in [
        "`size=N` (whole, from 1 to 10000",
        "at most 4000000 cells",
        "above 0, up to\n1000000, and point coordinates from -1000000 to 1000000",
    ] {
        assert!(doc.contains(prose), "docs/mission-files.md lacks '{prose}'");
    }
}

/// A mission with `size` UAVs declared and those of `written` written.
fn uavs(size: &str, written: impl Iterator<Item = usize>) -> String {
    let mut text = format!("[Global]\nmissionType=uav/hover\n[UavAgents]\nsize={size}\n");
    for i in written {
        text += &format!("{i}\\agentId={i}\n{i}\\initialPos=@Point({i} 0)\n");
    }
    text
}

#[test]
fn the_largest_array_is_read_and_missing_entries_are_listed_ten_at_most() {
    let m = parse(&uavs("10000", 1..=10000)).expect("10000 UAVs");
    assert_eq!(m.agents.len(), 10000);
    assert_eq!(m.agents[9999].id, 10000);
    assert_eq!(
        parse(&uavs("10000", 1..=1)).unwrap_err().to_string(),
        "m.ini:4: [UavAgents] size=10000 but entries 2, 3, 4, 5, 6, 7, 8, 9, 10, 11 and 9989 more \
         are missing: expected keys such as 2\\agentId for each of 1..=10000"
    );
    // Ten missing: all listed, no "more".
    assert_eq!(
        parse(&uavs("12", 1..=2)).unwrap_err().to_string(),
        "m.ini:4: [UavAgents] size=12 but entries 3, 4, 5, 6, 7, 8, 9, 10, 11, 12 are missing: \
         expected keys such as 3\\agentId for each of 1..=12"
    );
    assert!(
        parse(&uavs("13", 1..=2))
            .unwrap_err()
            .to_string()
            .contains("entries 3, 4, 5, 6, 7, 8, 9, 10, 11, 12 and 1 more are missing")
    );
}

#[test]
fn a_huge_size_is_refused_at_once() {
    let started = Instant::now();
    let err = parse(&uavs("100000000000", 1..=1)).unwrap_err().to_string();
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "took {:?}",
        started.elapsed()
    );
    assert_eq!(
        err,
        "m.ini:4: [UavAgents] size: expected a whole number of entries, found '100000000000' \
         (range: from 1 to 10000)"
    );
    for section in ["Obstacles", "AreasToExplore"] {
        let err = parse(&after(&format!("\n[{section}]\nsize=100000000000\n")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("(range: from 1 to 10000)"), "{err}");
    }
}

/// A mission with `cellSize` and one area of each size.
fn areas(cell_size: &str, sizes: &[&str]) -> String {
    let mut text = format!(
        "[Global]\nmissionType=uav/hover\ncellSize={cell_size}\n{AGENTS}[AreasToExplore]\nsize={}\n",
        sizes.len()
    );
    for (i, size) in sizes.iter().enumerate() {
        let i = i + 1;
        text += &format!("{i}\\areaId={i}\n{i}\\rectCenter=@Point(0 0)\n{i}\\rectSize={size}\n");
    }
    text
}

#[test]
fn a_tiny_cell_over_a_big_area_is_refused_on_the_areas_line() {
    let started = Instant::now();
    assert_eq!(
        parse(&areas("0.01", &["@Size(1000 1000)"]))
            .unwrap_err()
            .to_string(),
        "m.ini:12: [AreasToExplore] 1\\rectSize: this area makes 10000000000 cells of 0.01 m, \
         10000000000 in all areas: expected at most 4000000 cells in all areas (a larger [Global] \
         cellSize, or smaller areas)"
    );
    assert!(started.elapsed() < Duration::from_secs(1));
    // The largest grid: 2000 × 2000 cells of 1 m.
    assert!(parse(&areas("1", &["@Size(2000 2000)"])).is_ok());
    assert!(
        parse(&areas("1", &["@Size(2000 2001)"]))
            .unwrap_err()
            .to_string()
            .contains("this area makes 4002000 cells of 1 m, 4002000 in all areas")
    );
    // The maximum holds for all areas together: the one that passes it is named.
    assert!(parse(&areas("1", &["@Size(2000 1000)", "@Size(1000 2000)"])).is_ok());
    assert!(
        parse(&areas(
            "1",
            &["@Size(2000 1000)", "@Size(1000 2000)", "@Size(0.5 0.5)"]
        ))
        .unwrap_err()
        .to_string()
        .starts_with("m.ini:18: [AreasToExplore] 3\\rectSize: this area makes 1 cells of 1 m, 4000001 in all areas")
    );
    // A part of a cell still makes one: ⌈2.5 / 2⌉ × ⌈1 / 2⌉.
    assert!(
        parse(&areas("2", &["@Size(2.5 1)", "@Size(1000000 1000000)"]))
            .unwrap_err()
            .to_string()
            .contains("this area makes 250000000000 cells of 2 m, 250000000002 in all areas")
    );
}

#[test]
fn frame_size_times_frames_per_tick_is_bounded() {
    assert!(parse(&global("maxFrameSize=65536\nmaxFramesPerTick=16")).is_ok());
    assert!(parse(&global("maxFrameSize=1024\nmaxFramesPerTick=1024")).is_ok());
    assert_eq!(
        parse(&global("maxFrameSize=65536\nmaxFramesPerTick=17"))
            .unwrap_err()
            .to_string(),
        "m.ini:4: [Global] maxFramesPerTick: expected a whole number of frames, found '17' \
         (range: from 1 to 16 as maxFrameSize=65536 and maxFrameSize × maxFramesPerTick is at \
         most 1048576)"
    );
    // The key written last is refused, with the range the other leaves it.
    assert_eq!(
        parse(&global("maxFramesPerTick=1024\nmaxFrameSize=1025"))
            .unwrap_err()
            .to_string(),
        "m.ini:4: [Global] maxFrameSize: expected a whole number of bytes, found '1025' \
         (range: from 1 to 1024 as maxFramesPerTick=1024 and maxFrameSize × maxFramesPerTick \
         is at most 1048576)"
    );
    // With one of them at its default (256 bytes, 4 frames).
    assert!(
        parse(&global("maxFramesPerTick=1024\nmaxFrameSize=65536"))
            .unwrap_err()
            .to_string()
            .contains("maxFrameSize: expected a whole number of bytes, found '65536' (range: from 1 to 1024 as")
    );
    assert!(parse(&global("maxFramesPerTick=1024")).is_ok());
}

#[test]
fn huge_wall_clock_values_and_latencies_no_longer_pass() {
    // `Duration::from_secs_f64` panics on these; `sent_tick + latency` overflowed.
    for line in [
        "watchdog=1e300",
        "startupTimeout=1e20",
        "longLatency=1e300",
        "duration=1e300",
    ] {
        let err = parse(&global(line)).unwrap_err().to_string();
        assert!(err.starts_with("m.ini:3: [Global] "), "{err}");
    }
}
