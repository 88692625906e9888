//! Foxglove's well-known message types, JSON-encoded: the JSON schemas Foxglove publishes
//! (`schemas/`, from github.com/foxglove/schemas at dd8b4f3, MIT) and serde types that write
//! messages matching them, so that Foxglove and Lichtblick show a log with no extension.
//!
//! Only the types a swarm's log needs are here. Every field of a type is written, empty
//! arrays included: Foxglove's JSON decoding fills no defaults.
//!
//! ```
//! use foxglove_msgs::{Time, Log, LogLevel};
//! let log = Log {
//!     timestamp: Time::from_nanos(2_500_000),
//!     level: LogLevel::Warning,
//!     message: "agent 3 crashed".into(),
//!     name: "world".into(),
//!     file: String::new(),
//!     line: 0,
//! };
//! let json = serde_json::to_string(&log).unwrap();
//! assert!(json.starts_with(r#"{"timestamp":{"sec":0,"nsec":2500000},"level":3"#));
//! ```

use serde::Serialize;

/// A well-known schema: its name and JSON schema text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schema {
    /// As Foxglove names it (`foxglove.FrameTransforms`).
    pub name: &'static str,
    /// The JSON schema.
    pub json_schema: &'static str,
}

/// `foxglove.FrameTransforms`.
pub const FRAME_TRANSFORMS: Schema = Schema {
    name: "foxglove.FrameTransforms",
    json_schema: include_str!("../schemas/FrameTransforms.json"),
};
/// `foxglove.SceneUpdate`.
pub const SCENE_UPDATE: Schema = Schema {
    name: "foxglove.SceneUpdate",
    json_schema: include_str!("../schemas/SceneUpdate.json"),
};
/// `foxglove.Grid`.
pub const GRID: Schema = Schema {
    name: "foxglove.Grid",
    json_schema: include_str!("../schemas/Grid.json"),
};
/// `foxglove.PosesInFrame`.
pub const POSES_IN_FRAME: Schema = Schema {
    name: "foxglove.PosesInFrame",
    json_schema: include_str!("../schemas/PosesInFrame.json"),
};
/// `foxglove.Log`.
pub const LOG: Schema = Schema {
    name: "foxglove.Log",
    json_schema: include_str!("../schemas/Log.json"),
};

/// A time (or a duration): whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Time {
    pub sec: u64,
    /// 0..1e9.
    pub nsec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after zero.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A vector, m (or a scale).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<[f64; 3]> for Vector3 {
    fn from([x, y, z]: [f64; 3]) -> Self {
        Self { x, y, z }
    }
}

/// A 2D vector, m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Vector2 {
    pub x: f64,
    pub y: f64,
}

/// A rotation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    /// No rotation.
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// A position and an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    /// At `position`, not rotated.
    pub fn at(position: [f64; 3]) -> Self {
        Self {
            position: position.into(),
            orientation: Quaternion::default(),
        }
    }
}

/// A colour, each channel 0..1.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

/// A transform from `parent_frame_id` to `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransforms {
    pub transforms: Vec<FrameTransform>,
}

/// `foxglove.PosesInFrame`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosesInFrame {
    pub timestamp: Time,
    pub frame_id: String,
    pub poses: Vec<Pose>,
}

/// A log message's level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    Debug = 1,
    Info = 2,
    Warning = 3,
    Error = 4,
    Fatal = 5,
}

impl Serialize for LogLevel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

/// `foxglove.Log`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    pub timestamp: Time,
    pub level: LogLevel,
    pub message: String,
    /// The process or node that logged it.
    pub name: String,
    pub file: String,
    pub line: u32,
}

/// A field of a packed grid cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PackedElementField {
    pub name: String,
    /// Bytes from the start of the cell.
    pub offset: u32,
    /// Foxglove's `NumericType`: 1 is UINT8.
    #[serde(rename = "type")]
    pub numeric_type: u8,
}

/// `foxglove.NumericType` UINT8.
pub const UINT8: u8 = 1;

/// `foxglove.Grid`: cells in the x-y plane of `pose`, row by row; `data` is base64 in JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    pub timestamp: Time,
    pub frame_id: String,
    /// The grid's corner (cell 0's outer corner).
    pub pose: Pose,
    pub column_count: u32,
    pub cell_size: Vector2,
    pub row_stride: u32,
    pub cell_stride: u32,
    pub fields: Vec<PackedElementField>,
    pub data: String,
}

/// A key and a value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

/// A box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CubePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

/// A sphere (or an ellipsoid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

/// A cylinder (or a cone): `size` spans it, the scales shrink its ends.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// An arrow along the pose's x axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArrowPrimitive {
    pub pose: Pose,
    pub shaft_length: f64,
    pub shaft_diameter: f64,
    pub head_length: f64,
    pub head_diameter: f64,
    pub color: Color,
}

/// How a line's points join.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    /// 0-1, 1-2, ...
    Strip = 0,
    /// A strip closed back to the first point.
    Loop = 1,
    /// 0-1, 2-3, ...
    List = 2,
}

impl Serialize for LineType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

/// Lines.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub line_type: LineType,
    pub pose: Pose,
    /// m, or pixels when `scale_invariant`.
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// Triangles, three points (or indices) each.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// A text.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextPrimitive {
    pub pose: Pose,
    /// Faces the camera.
    pub billboard: bool,
    pub font_size: f64,
    pub scale_invariant: bool,
    pub color: Color,
    pub text: String,
}

/// An entity of a scene: primitives in `frame_id`, replacing the entity of the same id.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    /// Zero: until replaced or deleted.
    pub lifetime: Time,
    /// Moves with its frame after it is received.
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Vec<ArrowPrimitive>,
    pub cubes: Vec<CubePrimitive>,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub texts: Vec<TextPrimitive>,
    /// Models by URL or embedded data: none written here (empty).
    pub models: Vec<NoModel>,
}

/// The scene's models are never used here: meshes go as triangle lists.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum NoModel {}

/// An entity to delete.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    /// 0: the entity `id`; 1: every entity.
    #[serde(rename = "type")]
    pub deletion_type: u8,
    pub id: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}

/// `bytes` in base64 (RFC 4648, padded), as JSON carries a byte array.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for group in bytes.chunks(3) {
        let b = [
            group[0],
            *group.get(1).unwrap_or(&0),
            *group.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= group.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The bytes of base64 text (RFC 4648, padding optional), as [`base64`] writes it; `None`
/// for text that is not base64.
pub fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let bytes = text.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut n = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            n |= value(c)? << (18 - 6 * i);
        }
        let take = match chunk.len() {
            4 => 3,
            3 => 2,
            2 => 1,
            _ => return None,
        };
        out.extend_from_slice(&n.to_be_bytes()[1..1 + take]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_test_vectors() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }

    #[test]
    fn base64_decode_reads_back_what_base64_writes() {
        for input in ["", "f", "fo", "foo", "foob", "fooba", "foobar"] {
            assert_eq!(
                base64_decode(&base64(input.as_bytes())).as_deref(),
                Some(input.as_bytes())
            );
        }
        let all: Vec<u8> = (0..=255).collect();
        assert_eq!(base64_decode(&base64(&all)), Some(all));
        assert_eq!(base64_decode("Zm9v!"), None);
        assert_eq!(base64_decode("Z"), None);
    }

    #[test]
    fn times_split_into_seconds_and_nanoseconds() {
        assert_eq!(Time::from_nanos(0), Time { sec: 0, nsec: 0 });
        assert_eq!(
            Time::from_nanos(62_502_500_000),
            Time {
                sec: 62,
                nsec: 502_500_000
            }
        );
    }

    /// Every property a message writes is one its schema names, and every one the schema
    /// names is written (Foxglove fills no defaults).
    #[test]
    fn messages_write_exactly_the_fields_of_their_schemas() {
        fn keys(schema: &serde_json::Value) -> Vec<String> {
            let mut k: Vec<String> = schema["properties"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect();
            k.sort();
            k
        }
        fn fields(message: &serde_json::Value) -> Vec<String> {
            let mut k: Vec<String> = message.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        }
        let schema =
            |s: Schema| -> serde_json::Value { serde_json::from_str(s.json_schema).unwrap() };
        let t = Time::default();
        let log = serde_json::to_value(Log {
            timestamp: t,
            level: LogLevel::Info,
            message: String::new(),
            name: String::new(),
            file: String::new(),
            line: 0,
        })
        .unwrap();
        assert_eq!(fields(&log), keys(&schema(LOG)));
        let tf = FrameTransform {
            timestamp: t,
            parent_frame_id: "world".into(),
            child_frame_id: "uav_1".into(),
            translation: Vector3::default(),
            rotation: Quaternion::default(),
        };
        let tfs = serde_json::to_value(FrameTransforms {
            transforms: vec![tf],
        })
        .unwrap();
        let s = schema(FRAME_TRANSFORMS);
        assert_eq!(fields(&tfs), keys(&s));
        assert_eq!(
            fields(&tfs["transforms"][0]),
            keys(&s["properties"]["transforms"]["items"])
        );
        let grid = serde_json::to_value(Grid {
            timestamp: t,
            frame_id: String::new(),
            pose: Pose::default(),
            column_count: 0,
            cell_size: Vector2::default(),
            row_stride: 0,
            cell_stride: 0,
            fields: vec![],
            data: String::new(),
        })
        .unwrap();
        assert_eq!(fields(&grid), keys(&schema(GRID)));
        let poses = serde_json::to_value(PosesInFrame {
            timestamp: t,
            frame_id: String::new(),
            poses: vec![],
        })
        .unwrap();
        assert_eq!(fields(&poses), keys(&schema(POSES_IN_FRAME)));
        let s = schema(SCENE_UPDATE);
        let entity_schema = &s["properties"]["entities"]["items"];
        let color = Color::default();
        let pose = Pose::default();
        let entity = SceneEntity {
            arrows: vec![ArrowPrimitive {
                pose,
                shaft_length: 1.0,
                shaft_diameter: 1.0,
                head_length: 1.0,
                head_diameter: 1.0,
                color,
            }],
            cubes: vec![CubePrimitive {
                pose,
                size: Vector3::default(),
                color,
            }],
            spheres: vec![SpherePrimitive {
                pose,
                size: Vector3::default(),
                color,
            }],
            cylinders: vec![CylinderPrimitive {
                pose,
                size: Vector3::default(),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color,
            }],
            lines: vec![LinePrimitive {
                line_type: LineType::Loop,
                pose,
                thickness: 1.0,
                scale_invariant: false,
                points: vec![],
                color,
                colors: vec![],
                indices: vec![],
            }],
            triangles: vec![TriangleListPrimitive {
                pose,
                points: vec![],
                color,
                colors: vec![],
                indices: vec![],
            }],
            texts: vec![TextPrimitive {
                pose,
                billboard: true,
                font_size: 1.0,
                scale_invariant: true,
                color,
                text: String::new(),
            }],
            ..SceneEntity::default()
        };
        let update = serde_json::to_value(SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: t,
                deletion_type: 0,
                id: String::new(),
            }],
            entities: vec![entity],
        })
        .unwrap();
        assert_eq!(fields(&update), keys(&s));
        assert_eq!(fields(&update["entities"][0]), keys(entity_schema));
        assert_eq!(
            fields(&update["deletions"][0]),
            keys(&s["properties"]["deletions"]["items"])
        );
        for kind in [
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
        ] {
            assert_eq!(
                fields(&update["entities"][0][kind][0]),
                keys(&entity_schema["properties"][kind]["items"]),
                "{kind}"
            );
        }
    }
}
