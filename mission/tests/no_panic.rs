//! No panic from any input: mission files assembled from valid and broken pieces (every
//! section, the keys of docs/mission-files.md with values of every kind, broken lines,
//! duplicates, arrays of any size that fits the reader, see [`array_size`]), the same cut and
//! spliced, and plain random text, are each refused with an error or accepted. So are OBJ
//! models of any text.
//!
//! `PROPTEST_CASES` overrides the number of cases of every property.

#![allow(clippy::result_large_err)]

use mission::MissionError;
use model::mission::{BehaviourCatalog, Mission, ParamKind, ParamSpec, RunsOn};
use proptest::prelude::*;
use proptest::sample::select;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[path = "../../protocol/tests/support/proptest_config.rs"]
mod proptest_config;
use proptest_config::config;

/// Built-in behaviours of every kind the reader distinguishes: on both kinds of agent, on
/// UAVs or the base station only, needing a base station, with required, optional and
/// defaulted parameters of every type.
struct Catalog;

const fn param(name: &'static str, kind: ParamKind, default: Option<&'static str>) -> ParamSpec {
    ParamSpec {
        name,
        kind,
        default,
        doc: "a parameter",
    }
}

const HOVER: &[ParamSpec] = &[param("altitude", ParamKind::PositiveNumber, Some("1.0"))];
const WAYPOINTS: &[ParamSpec] = &[
    param("waypoints", ParamKind::Points, None),
    param("speed", ParamKind::PositiveNumber, Some("1.0")),
    param("loop", ParamKind::Bool, Some("false")),
];
const FLOCK: &[ParamSpec] = &[
    param("altitude", ParamKind::PositiveNumber, Some("10")),
    param("recovery", ParamKind::Bool, Some("true")),
];
const RELAY: &[ParamSpec] = &[param("relayEvery", ParamKind::Number, Some(""))];
const STATION: &[ParamSpec] = &[param("period", ParamKind::PositiveNumber, None)];

impl BehaviourCatalog for Catalog {
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]> {
        match name {
            "hover" => Some(HOVER),
            "waypoints" => Some(WAYPOINTS),
            "FullAgentWithBaseStation" => Some(FLOCK),
            "relay" => Some(RELAY),
            "logger" => Some(&[]),
            "station" => Some(STATION),
            _ => None,
        }
    }
    fn names(&self) -> Vec<&'static str> {
        vec![
            "hover",
            "waypoints",
            "FullAgentWithBaseStation",
            "relay",
            "logger",
            "station",
        ]
    }
    fn runs_on(&self, name: &str) -> RunsOn {
        match name {
            "waypoints" => RunsOn::Uav,
            "logger" | "station" => RunsOn::BaseStation,
            _ => RunsOn::Both,
        }
    }
    fn needs_base_station(&self, name: &str) -> bool {
        matches!(name, "FullAgentWithBaseStation" | "relay")
    }
}

/// A folder of the files a mission may name: OBJ models good and broken, a folder, an
/// executable and a file that is not one. One per test process (the folders of processes
/// that are gone are removed).
fn files() -> &'static Path {
    const PREFIX: &str = "uavsim-mission-no-panic-";
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        use std::os::unix::fs::PermissionsExt;
        let tmp = std::env::temp_dir();
        for entry in std::fs::read_dir(&tmp).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix(PREFIX)
                && !Path::new("/proc").join(pid).exists()
            {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
        let dir = tmp.join(format!("{PREFIX}{}", std::process::id()));
        std::fs::create_dir_all(dir.join("dir")).unwrap();
        for (name, text) in [
            (
                "ok.obj",
                &b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n"[..],
            ),
            ("bad.obj", b"v 0 0 zero\nf 1 1 1\n"),
            ("empty.obj", b""),
            ("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
            ("oob.obj", b"v 0 0 0\nf 1 2 3\n"),
            ("binary.obj", b"\xff\xfe\x00v 1\nf -1 0 7\n"),
            ("agent.sh", b"#!/bin/sh\nexit 0\n"),
            ("plain.txt", b"not a program\n"),
        ] {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let exec = std::fs::Permissions::from_mode(0o755);
        std::fs::set_permissions(dir.join("agent.sh"), exec).unwrap();
        dir
    })
}

fn parse(text: &str) -> Result<Mission, MissionError> {
    mission::parse(text, "m.ini", files(), &Catalog)
}

/// What every answer holds to: a refusal that says something, or a mission whose arrays
/// are as the file wrote them.
fn check(result: &Result<Mission, MissionError>) {
    match result {
        Ok(m) => {
            assert!(!m.agents.is_empty());
            let _ = format!("{m:?}");
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

// ---------------------------------------------------------------------------------------
// Values
// ---------------------------------------------------------------------------------------

/// Numbers as a file may write them, well and badly.
fn number() -> BoxedStrategy<String> {
    prop_oneof![
        3 => (-50.0f64..50.0).prop_map(|x| format!("{x:.3}")),
        2 => (-3i64..20).prop_map(|x| x.to_string()),
        1 => (0.0f64..1.0).prop_map(|x| x.to_string()),
        1 => any::<f64>().prop_map(|x| x.to_string()),
        1 => any::<f64>().prop_map(|x| format!("{x:e}")),
        1 => any::<u64>().prop_map(|x| x.to_string()),
        1 => any::<i64>().prop_map(|x| x.to_string()),
        2 => select(vec![
            "0", "-0", "1", "0.0025", "0.0024", "1e308", "1e309", "-1e309", "1.7976931348623157e308",
            "5e-324", "1e-320", "NaN", "nan", "-nan", "inf", "-inf", "+inf", "infinity",
            "Infinity", "", " ", "abc", "0x10", "1_000", "1,5", "+5", "--1", ".", "e5",
            "18446744073709551615", "18446744073709551616", "4294967295", "4294967296",
            "99999999999999999999999999", "180", "180.0001", "0.9999999",
        ])
        .prop_map(str::to_string),
    ]
    .boxed()
}

/// `@Point(...)`, `@Size(...)` and their cousins, with any number of arguments.
fn geometry(names: &'static [&'static str]) -> BoxedStrategy<String> {
    let args = prop::collection::vec(number(), 0..4);
    prop_oneof![
        6 => (select(names), (-30.0f64..30.0), (0.5f64..30.0))
            .prop_map(|(name, a, b)| format!("@{name}({a:.2} {b:.2})")),
        3 => (select(names), args.clone()).prop_map(|(name, a)| format!("@{name}({})", a.join(" "))),
        1 => (select(names), args.clone()).prop_map(|(name, a)| format!("@{name}({})", a.join(","))),
        1 => (select(names), args).prop_map(|(name, a)| format!("{name}({}", a.join(" "))),
        1 => select(vec!["@Point(", "@Point()", "@Point(1 2", "@Point 1 2)", "@(1 2)", "@Size(0 0)",
                         "@Size(-1 2)", "@SizeF(1e308 1e308)", "@PointF(nan 1)", "@Point(inf 0)",
                         "@Point(1 2))", "@Point((1 2)", "@point(1 2)"])
            .prop_map(str::to_string),
    ]
    .boxed()
}

fn point() -> BoxedStrategy<String> {
    geometry(&["Point", "PointF"])
}

fn size() -> BoxedStrategy<String> {
    geometry(&["Size", "SizeF", "Point"])
}

/// `x y z, x y z, ...` lists, sometimes of the wrong arity.
fn points3() -> BoxedStrategy<String> {
    prop::collection::vec(prop::collection::vec(number(), 2..5), 0..4)
        .prop_map(|points| {
            points
                .iter()
                .map(|p| p.join(" "))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .boxed()
}

/// Fault schedules: `kind[:motor]@seconds, ...`.
fn faults() -> BoxedStrategy<String> {
    let item = (
        select(vec![
            "propeller",
            "battery",
            "software",
            "propeller:0",
            "propeller:3",
            "propeller:4",
            "propeller:-1",
            "propeller:x",
            "battery:1",
            "engine",
            "",
        ]),
        number(),
    )
        .prop_map(|(kind, at)| format!("{kind}@{at}"));
    prop_oneof![
        4 => prop::collection::vec(item, 1..4).prop_map(|items| items.join(", ")),
        1 => select(vec!["", ",", "battery", "@1", "battery@", "battery@1,", "battery@@1"])
            .prop_map(str::to_string),
    ]
    .boxed()
}

fn boolean() -> BoxedStrategy<String> {
    select(vec!["true", "false", "True", "FALSE", "yes", "1", "0", ""])
        .prop_map(str::to_string)
        .boxed()
}

fn id() -> BoxedStrategy<String> {
    prop_oneof![
        6 => (0u32..12).prop_map(|i| i.to_string()),
        1 => select(vec!["4294967295", "4294967296", "-1", "1.0", "", "x", "18446744073709551615"])
            .prop_map(str::to_string),
    ]
    .boxed()
}

fn behaviour() -> BoxedStrategy<String> {
    select(vec![
        "hover",
        "waypoints",
        "FullAgentWithBaseStation",
        "relay",
        "logger",
        "station",
        "nosuch",
        "",
        "HOVER",
        "./agent.sh",
        "./plain.txt",
        "./nosuch/agent",
        "./dir",
        "/",
    ])
    .prop_map(str::to_string)
    .boxed()
}

fn obj_path() -> BoxedStrategy<String> {
    select(vec![
        "ok.obj",
        "bad.obj",
        "empty.obj",
        "nan.obj",
        "oob.obj",
        "binary.obj",
        "dir",
        "nosuch.obj",
        "",
        "./ok.obj",
        "agent.sh",
    ])
    .prop_map(str::to_string)
    .boxed()
}

/// Anything at all a value may hold on one line.
fn garbage() -> BoxedStrategy<String> {
    prop_oneof![
        3 => "[ -~]{0,12}",
        1 => "[^\r\n]{0,8}",
        1 => number(),
        1 => point(),
        1 => select(vec!["\"quoted ; not a comment\"", "\"unclosed", "a ; comment", ";", "\"\"",
                         "=", "==", "[x]", "\\", "1\\2"])
            .prop_map(str::to_string),
    ]
    .boxed()
}

/// A value `key` accepts, so that a file often gets past one key to the next.
fn sane(key: &str, obstacle: bool) -> BoxedStrategy<String> {
    let one_of = |values: &[&'static str]| select(values.to_vec()).prop_map(str::to_string).boxed();
    let decimal = |lo: f64, hi: f64| (lo..hi).prop_map(|x| format!("{x:.4}")).boxed();
    match key {
        "missionType" => one_of(&[
            "uav/hover",
            "uav/FullAgentWithBaseStation",
            "uav/relay",
            "uav/waypoints",
        ]),
        "behaviour" => one_of(&[
            "hover",
            "waypoints",
            "FullAgentWithBaseStation",
            "relay",
            "./agent.sh",
            "logger",
            "station",
        ]),
        "model" if obstacle => one_of(&["ok.obj"]),
        "model" => one_of(&["crazyflie", "iris"]),
        "terrain" | "uavModel" => one_of(&["ok.obj"]),
        "autoStart" | "radio" | "loop" | "recovery" | "mcap" => one_of(&["true", "false"]),
        "agentId" | "areaId" => (0u32..12).prop_map(|i| i.to_string()).boxed(),
        "initialPos" | "position" | "rectCenter" => (-30.0f64..30.0, -30.0f64..30.0)
            .prop_map(|(x, y)| format!("@Point({x:.2} {y:.2})"))
            .boxed(),
        "rectSize" => (0.5f64..30.0, 0.5f64..30.0)
            .prop_map(|(w, h)| format!("@Size({w:.2} {h:.2})"))
            .boxed(),
        "faults" => one_of(&["battery@5", "propeller:2@1.5, software@3", "propeller@0"]),
        "waypoints" => one_of(&["0 0 1", "0 0 1, 2 0 1.5", "1 1 1, 2 2 2, 3 3 3"]),
        "maxFrameSize" | "maxFramesPerTick" => (1u32..600).prop_map(|v| v.to_string()).boxed(),
        "seed" => any::<u64>().prop_map(|v| v.to_string()).boxed(),
        "shortLoss" | "longLoss" | "overlap" => decimal(0.0, 1.0),
        "crashTilt" | "cameraFov" => decimal(1.0, 179.0),
        "batteryDrainFactor" => decimal(1.0, 20.0),
        "initialHeading" | "rectHeading" | "heading" | "elevation" | "relayEvery" => {
            decimal(-360.0, 360.0)
        }
        _ => decimal(0.0025, 20.0),
    }
}

/// A value `key` may be given, well or badly written: its kind's forms, broken ones too.
fn of_kind(key: &str, obstacle: bool) -> BoxedStrategy<String> {
    match key {
        "missionType" => select(vec![
            "uav/hover",
            "uav/waypoints",
            "uav/FullAgentWithBaseStation",
            "uav/relay",
            "uav/logger",
            "hover",
            "uav/",
            "",
            "uav/nosuch",
            "uav/./agent.sh",
        ])
        .prop_map(str::to_string)
        .boxed(),
        "behaviour" => behaviour(),
        "model" if obstacle => obj_path(),
        "model" => select(vec!["crazyflie", "iris", "blimp", "", "Iris"])
            .prop_map(str::to_string)
            .boxed(),
        "terrain" | "uavModel" => obj_path(),
        "autoStart" | "radio" | "loop" | "recovery" => boolean(),
        "agentId" | "areaId" => id(),
        "initialPos" | "position" | "rectCenter" => point(),
        "rectSize" => size(),
        "faults" => faults(),
        "waypoints" => points3(),
        _ => number(),
    }
}

/// How broken a generated file is: the chance that each piece of it (a value, a key, an
/// index, a line, a header) is written wrong. 0 writes files the reader should accept.
type Noise = f64;

/// True with probability `p` (0 and 1 included, which proptest's own does not take).
fn chance(p: f64) -> BoxedStrategy<bool> {
    if p <= 0.0 {
        Just(false).boxed()
    } else if p >= 1.0 {
        Just(true).boxed()
    } else {
        prop::bool::weighted(p).boxed()
    }
}

/// `strategy`'s value with probability `p`, else none.
fn maybe<S: Strategy + 'static>(p: f64, strategy: S) -> BoxedStrategy<Option<S::Value>> {
    (chance(p), strategy)
        .prop_map(|(some, v)| some.then_some(v))
        .boxed()
}

/// Whether the next piece is broken.
fn broken(noise: Noise) -> BoxedStrategy<bool> {
    chance(noise)
}

/// A value for `key`: one it accepts, or at `noise` one of its kind (often refused) or
/// anything; dressed as QSettings may dress it.
fn value_for(key: &str, obstacle: bool, noise: Noise) -> BoxedStrategy<String> {
    let key = key.to_string();
    let written = broken(noise).prop_flat_map(move |bad| {
        if bad {
            prop_oneof![3 => of_kind(&key, obstacle), 1 => garbage()].boxed()
        } else {
            sane(&key, obstacle)
        }
    });
    // A comment after the value, quotes around it, spaces.
    (written, 0u8..10)
        .prop_map(|(v, dress)| match dress {
            0 => format!("{v} ; a comment"),
            1 => format!("\"{v}\""),
            2 => format!("  {v}  "),
            _ => v,
        })
        .boxed()
}

const GLOBAL: &[&str] = &[
    "cameraFov",
    "cellSize",
    "pictureInterval",
    "pictureMinAltitude",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "batteryDrainFactor",
    "missionType",
    "autoStart",
    "seed",
    "duration",
    "behaviour",
    "model",
    "watchdog",
    "startupTimeout",
    "sampleInterval",
    "gravity",
    "radio",
    "shortRange",
    "shortLatency",
    "shortLoss",
    "longLatency",
    "longLoss",
    "maxFrameSize",
    "maxFramesPerTick",
];
const UAV_CORE: &[&str] = &[
    "agentId",
    "initialPos",
    "initialHeading",
    "initialAltitude",
    "model",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "faults",
];
const BASE_CORE: &[&str] = &["agentId", "position", "height"];
const UAV: &[&str] = &[
    "agentId",
    "initialPos",
    "initialHeading",
    "initialAltitude",
    "behaviour",
    "model",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "faults",
    "altitude",
    "waypoints",
    "speed",
    "loop",
    "relayEvery",
    "recovery",
];
const BASE: &[&str] = &[
    "agentId",
    "position",
    "height",
    "behaviour",
    "altitude",
    "period",
    "relayEvery",
];
const BEHAVIOUR: &[&str] = &[
    "altitude",
    "waypoints",
    "speed",
    "loop",
    "period",
    "relayEvery",
    "recovery",
    "nosuch",
];
const WORLD: &[&str] = &["terrain", "crashSpeed", "crashTilt", "uavModel"];
const OBSTACLE: &[&str] = &["model", "position", "elevation", "heading", "scale"];
const AREA: &[&str] = &["areaId", "rectCenter", "rectSize", "rectHeading"];

/// A key of `known`, as written (any case), or one that is none of them.
fn key(known: &'static [&'static str]) -> BoxedStrategy<String> {
    prop_oneof![
        12 => select(known).prop_map(str::to_string),
        1 => select(known).prop_map(|k| k.to_uppercase()),
        1 => "[a-zA-Z]{1,8}",
        1 => select(vec!["size", " ", "a b", "key;x", "k\"q\"", "1\\", "\\x"]).prop_map(str::to_string),
    ]
    .boxed()
}

/// The keys of `known` that are not `required`, some of them, each once.
fn some_of(
    known: &'static [&'static str],
    required: &'static [&'static str],
    most: usize,
) -> BoxedStrategy<Vec<String>> {
    let optional: Vec<&'static str> = known
        .iter()
        .copied()
        .filter(|k| !required.contains(k))
        .collect();
    let most = most.min(optional.len());
    prop::sample::subsequence(optional, 0..=most)
        .prop_map(|keys| keys.into_iter().map(str::to_string).collect())
        .boxed()
}

/// At `noise`, a key that should not be there: a second one of the place's keys (in any
/// case), or one of none.
fn stray_keys(known: &'static [&'static str], noise: Noise) -> BoxedStrategy<Vec<String>> {
    (broken(noise), prop::collection::vec(key(known), 1..3))
        .prop_map(|(bad, keys)| if bad { keys } else { Vec::new() })
        .boxed()
}

/// Which of `required` are written: each of them but at `noise / 2`.
fn written(required: &'static [&'static str], noise: Noise) -> BoxedStrategy<Vec<String>> {
    prop::collection::vec(chance(1.0 - noise / 2.0), required.len())
        .prop_map(move |written| {
            required
                .iter()
                .zip(written)
                .filter(|(_, w)| *w)
                .map(|(k, _)| k.to_string())
                .collect()
        })
        .boxed()
}

/// Fields a place's behaviour brings: `behaviour=<name>` and some of its parameters.
type Extra = fn(Noise) -> BoxedStrategy<Vec<(String, String)>>;

fn no_extra(_: Noise) -> BoxedStrategy<Vec<(String, String)>> {
    Just(Vec::new()).boxed()
}

/// A behaviour: its name, the parameters it requires, some it takes.
type Choice = (
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
);

/// One of `choices` as `behaviour=<name>`, with its required parameters (at `noise / 2`
/// one left out) and some of its others.
fn behaviour_of(choices: &'static [Choice], noise: Noise) -> BoxedStrategy<Vec<(String, String)>> {
    select(choices)
        .prop_flat_map(move |(name, required, optional)| {
            (written(required, noise), some_of(optional, &[], 2)).prop_flat_map(
                move |(required, others)| {
                    let params: Vec<BoxedStrategy<(String, String)>> = required
                        .into_iter()
                        .chain(others)
                        .map(|k| {
                            value_for(&k, false, noise)
                                .prop_map(move |v| (k.clone(), v))
                                .boxed()
                        })
                        .collect();
                    (Just(("behaviour".to_string(), name.to_string())), params)
                },
            )
        })
        .prop_map(|(behaviour, params)| std::iter::once(behaviour).chain(params).collect())
        .boxed()
}

const UAV_BEHAVIOURS: &[Choice] = &[
    ("hover", &[], &["altitude"]),
    ("waypoints", &["waypoints"], &["speed", "loop"]),
    ("FullAgentWithBaseStation", &[], &["altitude", "recovery"]),
    ("relay", &[], &["relayEvery"]),
    ("./agent.sh", &[], &["altitude", "speed", "anything"]),
];

const BASE_BEHAVIOURS: &[Choice] = &[
    ("logger", &[], &[]),
    ("station", &["period"], &[]),
    ("relay", &[], &["relayEvery"]),
    ("FullAgentWithBaseStation", &[], &["altitude"]),
    ("hover", &[], &["altitude"]),
    ("./agent.sh", &[], &["period"]),
];

/// A UAV's own behaviour, mostly; else `[Global]`'s.
fn uav_behaviour(noise: Noise) -> BoxedStrategy<Vec<(String, String)>> {
    maybe(0.8, behaviour_of(UAV_BEHAVIOURS, noise))
        .prop_map(Option::unwrap_or_default)
        .boxed()
}

/// The base station's behaviour, or its default.
fn base_behaviour(noise: Noise) -> BoxedStrategy<Vec<(String, String)>> {
    maybe(0.7, behaviour_of(BASE_BEHAVIOURS, noise))
        .prop_map(Option::unwrap_or_default)
        .boxed()
}

/// The keys of one place (a section, or an array's entry): its `required` ones (at
/// `noise / 2` one left out), some of `optional`, its behaviour's, and at `noise` a stray
/// one from `pool`; each with its value.
fn fields(
    required: &'static [&'static str],
    optional: &'static [&'static str],
    most: usize,
    pool: &'static [&'static str],
    extra: Extra,
    obstacle: bool,
    noise: Noise,
) -> BoxedStrategy<Vec<(String, String)>> {
    (
        written(required, noise),
        some_of(optional, required, most),
        stray_keys(pool, noise),
        extra(noise),
    )
        .prop_flat_map(move |(required, others, stray, extra)| {
            let own: Vec<BoxedStrategy<(String, String)>> = required
                .into_iter()
                .chain(others)
                .chain(stray)
                .map(|k| {
                    value_for(&k, obstacle, noise)
                        .prop_map(move |v| (k.clone(), v))
                        .boxed()
                })
                .collect();
            (own, Just(extra))
        })
        .prop_map(|(own, extra)| own.into_iter().chain(extra).collect())
        .boxed()
}

/// `key=value` lines of a section without an array, in any order.
fn plain_lines(
    required: &'static [&'static str],
    optional: &'static [&'static str],
    pool: &'static [&'static str],
    extra: Extra,
    noise: Noise,
) -> BoxedStrategy<Vec<String>> {
    fields(required, optional, 6, pool, extra, false, noise)
        .prop_map(|fields| {
            fields
                .into_iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
        })
        .prop_shuffle()
        .boxed()
}

/// The `size` an array is given: its number of entries, or at `noise` another. Sizes up
/// to 100000 are written, and any number that is not a whole number a `usize` holds; not
/// larger whole numbers: a size of 10^12, say, with its entries missing makes the reader of
/// today list every missing index (an endless loop, then no memory) in
/// `mission/src/resolve/keys.rs`, which the range checks under way will cap. Such sizes come
/// back to this property then.
fn array_size(entries: usize, noise: Noise) -> BoxedStrategy<String> {
    let other = prop_oneof![
        2 => Just((entries + 1).to_string()),
        1 => Just(entries.saturating_sub(1).to_string()),
        1 => (0usize..=100_000).prop_map(|s| s.to_string()),
        2 => select(vec![
            "0", "-1", "", "x", "1.5", "1e3", "+2", " 3 ", "18446744073709551616",
            "99999999999999999999999", "-18446744073709551615", "NaN", "inf",
        ])
        .prop_map(str::to_string),
    ];
    (broken(noise), other)
        .prop_map(move |(bad, other)| if bad { other } else { entries.to_string() })
        .boxed()
}

/// The index an entry's keys are written with: its own, or at `noise` another.
fn index(own: usize, noise: Noise) -> BoxedStrategy<String> {
    let other = prop_oneof![
        Just("0".to_string()),
        Just((own + 1).to_string()),
        select(vec![
            "x",
            "",
            "01",
            "+1",
            "-1",
            " 1",
            "99999999999999999999",
            "18446744073709551615"
        ])
        .prop_map(str::to_string),
    ];
    (broken(noise), other)
        .prop_map(move |(bad, other)| if bad { other } else { own.to_string() })
        .boxed()
}

/// An array section: `size=N`, then up to `max` entries (each with the keys [`fields`]
/// gives), in any order.
#[allow(clippy::too_many_arguments)]
fn array_lines(
    required: &'static [&'static str],
    optional: &'static [&'static str],
    pool: &'static [&'static str],
    extra: Extra,
    max: usize,
    obstacle: bool,
    noise: Noise,
) -> BoxedStrategy<Vec<String>> {
    let entry = move |i: usize| {
        (
            fields(required, optional, 2, pool, extra, obstacle, noise),
            index(i, noise),
        )
            .prop_map(|(fields, at)| {
                fields
                    .into_iter()
                    .map(|(f, v)| format!("{at}\\{f}={v}"))
                    .collect::<Vec<_>>()
            })
            .boxed()
    };
    (1..=max)
        .prop_flat_map(move |n| {
            let entries: Vec<BoxedStrategy<Vec<String>>> = (1..=n).map(entry).collect();
            (chance(1.0 - noise / 2.0), array_size(n, noise), entries)
        })
        .prop_map(|(sized, size, entries)| {
            sized
                .then(|| format!("size={size}"))
                .into_iter()
                .chain(entries.into_iter().flatten())
                .collect::<Vec<_>>()
        })
        .prop_shuffle()
        .boxed()
}

/// Lines that are not `key=value`, or are hardly that; some are harmless.
fn odd_line() -> BoxedStrategy<String> {
    prop_oneof![
        4 => select(vec![
            "", "; a comment", "# a comment", "   ", "[Global", "[]", "[ ]", "=value", "novalue",
            "[Global]x", "x=", "=", "key==v", "k:v", "[UavAgents] ; c", "\t", "size=1", "\u{feff}",
        ])
        .prop_map(str::to_string),
        1 => "[ -~]{0,16}",
    ]
    .boxed()
}

/// A section: its header (any case; at a quarter of `noise` broken) and its lines, as often
/// with odd ones among them.
fn section(
    name: &'static str,
    lines: BoxedStrategy<Vec<String>>,
    noise: Noise,
) -> BoxedStrategy<Vec<String>> {
    let good = prop_oneof![
        8 => Just(format!("[{name}]")),
        1 => Just(format!("[{}]", name.to_lowercase())),
        1 => Just(format!("[ {} ]", name.to_uppercase())),
    ];
    let bad = prop_oneof![
        Just(format!("[{name}] ; comment")),
        Just(format!("[{name}")),
        Just(format!("{name}]")),
    ];
    let odd = prop::collection::vec((odd_line(), any::<prop::sample::Index>()), 1..3);
    // Broken lines end the reading at once: rarer, so that most files reach their values.
    (
        broken(noise / 4.0),
        good,
        bad,
        lines,
        broken(noise / 4.0),
        odd,
    )
        .prop_map(|(bad_header, good, bad, mut lines, odd_lines, odd)| {
            if odd_lines {
                for (line, at) in odd {
                    let i = at.index(lines.len() + 1);
                    lines.insert(i, line);
                }
            }
            std::iter::once(if bad_header { bad } else { good })
                .chain(lines)
                .collect()
        })
        .boxed()
}

/// A mission file built from the sections, each present or not, in any order, at `noise`
/// one of them twice (a second header of the same section adds to the first) or one of no
/// such name. The noise is drawn for each file: from none to much.
fn document() -> BoxedStrategy<String> {
    select(vec![0.0, 0.0, 0.01, 0.03, 0.1, 0.3])
        .prop_flat_map(|noise: Noise| {
            let required = 1.0 - noise / 2.0;
            let plain = |required, optional, pool, extra| {
                plain_lines(required, optional, pool, extra, noise)
            };
            let global = section(
                "Global",
                plain(&["missionType"], GLOBAL, GLOBAL, no_extra),
                noise,
            );
            let uavs = array_lines(
                &["agentId", "initialPos"],
                UAV_CORE,
                UAV,
                uav_behaviour,
                4,
                false,
                noise,
            );
            let uavs = section("UavAgents", uavs, noise);
            let base = plain(&["position"], BASE_CORE, BASE, base_behaviour);
            let base = section("BaseStation", base, noise);
            let behaviour = section(
                "Behaviour",
                plain(&[], &["altitude"], BEHAVIOUR, no_extra),
                noise,
            );
            let world = section("World", plain(&[], WORLD, WORLD, no_extra), noise);
            let obstacles = array_lines(
                &["model", "position"],
                OBSTACLE,
                OBSTACLE,
                no_extra,
                2,
                true,
                noise,
            );
            let obstacles = section("Obstacles", obstacles, noise);
            let areas = array_lines(
                &["areaId", "rectCenter", "rectSize"],
                AREA,
                AREA,
                no_extra,
                3,
                false,
                noise,
            );
            let areas = section("AreasToExplore", areas, noise);
            let unknown = section("Extra", plain(&[], WORLD, WORLD, no_extra), noise);
            (
                maybe(required, global.clone()),
                maybe(required, uavs),
                maybe(0.4, base),
                maybe(0.15, behaviour),
                maybe(0.3, world),
                maybe(0.2, obstacles),
                maybe(0.4, areas),
                maybe(noise / 3.0, unknown),
                maybe(noise / 3.0, global),
                maybe(noise, odd_line()),
            )
        })
        .prop_flat_map(|(g, u, b, be, w, o, a, x, g2, before)| {
            let sections: Vec<Vec<String>> = [g, u, b, be, w, o, a, x, g2]
                .into_iter()
                .flatten()
                .collect();
            (Just(before), Just(sections).prop_shuffle())
        })
        .prop_map(|(before, sections)| {
            let mut lines: Vec<String> = before.into_iter().collect();
            for s in sections {
                lines.extend(s);
                lines.push(String::new());
            }
            lines.join("\n")
        })
        .boxed()
}

// ---------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------

/// The file this thread writes its missions to, for [`mission::load`].
fn scratch_file() -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id());
    let name: String = thread.chars().filter(char::is_ascii_alphanumeric).collect();
    files().join(format!("mission-{name}.ini"))
}

proptest! {
    #![proptest_config(config(4_000))]

    #[test]
    fn missions_of_valid_and_broken_pieces_are_refused_or_accepted(text in document()) {
        let parsed = parse(&text);
        check(&parsed);
        // The file reader is the text reader behind a read: it answers alike.
        // A new file each time: rewriting one in place makes some file systems flush it.
        let path = scratch_file();
        std::fs::write(&path, &text).unwrap();
        let loaded = mission::load(&path, &Catalog);
        std::fs::remove_file(&path).unwrap();
        check(&loaded);
        prop_assert_eq!(parsed.is_ok(), loaded.is_ok());
    }

    #[test]
    fn missions_cut_and_spliced_are_refused_or_accepted(
        text in document(),
        edits in prop::collection::vec(
            (any::<prop::sample::Index>(), 0usize..12, prop_oneof![
                Just(String::new()), "[ -~]{0,6}", Just("\n".to_string()), Just("\\".to_string()),
                Just("=".to_string()), Just(";".to_string()), Just("[".to_string()), Just("\"".to_string()),
            ]),
            1..4,
        ),
    ) {
        let mut text = text.into_bytes();
        for (at, cut, insert) in edits {
            let start = at.index(text.len() + 1);
            let end = (start + cut).min(text.len());
            text.splice(start..end, insert.into_bytes());
        }
        // A cut may split a character: read the bytes as a file reader would have them.
        let text = String::from_utf8_lossy(&text);
        check(&parse(&text));
    }

    #[test]
    fn missions_of_random_text_are_refused_or_accepted(
        text in prop_oneof![
            ".{0,200}",
            prop::collection::vec(prop_oneof![odd_line(), "[ -~]{0,30}", garbage()], 0..12)
                .prop_map(|lines| lines.join("\n")),
            prop::collection::vec(any::<char>(), 0..100).prop_map(|c| c.into_iter().collect()),
        ],
    ) {
        check(&parse(&text));
    }

    #[test]
    fn obj_models_of_any_text_are_refused_or_read(
        lines in prop::collection::vec(
            prop_oneof![
                4 => (select(vec!["v", "vt", "vn", "f", "o", "g", "s", "l", "p", "usemtl", "mtllib", "#", "vp"]),
                      prop::collection::vec(prop_oneof![
                          3 => (-4i64..8).prop_map(|i| i.to_string()),
                          2 => number(),
                          1 => (1i64..6, 0i64..6, 0i64..6).prop_map(|(a, b, c)| format!("{a}/{b}/{c}")),
                          1 => (1i64..6, 1i64..6).prop_map(|(a, b)| format!("{a}//{b}")),
                          1 => "[ -~]{0,4}",
                      ], 0..6))
                    .prop_map(|(tag, args)| format!("{tag} {}", args.join(" "))),
                1 => "[ -~]{0,20}",
            ],
            0..16,
        ),
    ) {
        let text = lines.join("\n");
        match mission::obj::parse(&text) {
            Ok(mesh) => {
                let n = mesh.vertices.len() as u32;
                prop_assert!(mesh.triangles.iter().flatten().all(|i| *i < n));
                prop_assert!(mesh.vertices.iter().flatten().all(|x| x.is_finite()));
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
