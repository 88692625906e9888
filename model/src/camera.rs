//! The camera as a sensor the world simulates, and the picture report that any behaviour
//! forwards towards the base station.
//!
//! A UAV asks for a picture in its command for a tick (`AgentCommand::picture`); the world
//! takes it from the UAV's true pose at that tick and gives it the id ([`PictureId`]) of the
//! UAV and its running number, which the agent knows too: both apply [`check`] to the same
//! state. What reaches the base station is scored by id, never by anything a message says
//! about where a picture was taken. The encoding of a report frame and the rule for relayed
//! ids are in `docs/protocol.md`, section 3.

use crate::coverage::CameraSpec;
use serde::{Deserialize, Serialize};

/// A picture's id: the UAV it was issued to and that UAV's running number (1 for its first
/// picture), so both the world and the agent know it without asking each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PictureId {
    /// The agent id of the UAV that took it.
    pub agent: u32,
    /// Its running number on that UAV, from 1.
    pub seq: u32,
}

/// Pictures forwarded by id: the one message the world reads in any behaviour's traffic.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PictureReport {
    /// The pictures, in the sender's order.
    pub ids: Vec<PictureId>,
}

/// The first bytes of every picture report frame: 0xFF (a varint continuation byte, which no
/// postcard bool, option or small enum tag is), `PR`, and the encoding's version.
pub const REPORT_TAG: [u8; 4] = [0xFF, b'P', b'R', 1];

/// Why the camera refused a picture.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// The UAV is below the mission's `pictureMinAltitude` (or its altitude is not finite).
    #[error("altitude {altitude_m} m is below the camera's minimum of {min_altitude_m} m")]
    BelowMinAltitude {
        /// The UAV's altitude, m.
        altitude_m: f64,
        /// `pictureMinAltitude`, m.
        min_altitude_m: f64,
    },
    /// The last picture is less than `pictureInterval` old.
    #[error("the last picture was taken at tick {last_tick}; the next may be at tick {next_tick}")]
    TooSoon {
        /// The tick of the last picture.
        last_tick: u64,
        /// The first tick the camera takes one again.
        next_tick: u64,
    },
    /// The run has ended (a behaviour's `finish`): no picture leaves any more.
    #[error("the run is over: the camera takes no more pictures")]
    RunOver,
}

/// Whether a UAV at `altitude_m` may take a picture at `tick`, its last one taken at
/// `last_tick`: the rule the agent's camera and the world both apply.
pub fn check(
    camera: &CameraSpec,
    tick: u64,
    altitude_m: f64,
    last_tick: Option<u64>,
) -> Result<(), CameraError> {
    // Written so that a NaN altitude is refused.
    if !(altitude_m.is_finite() && altitude_m >= camera.min_altitude_m) {
        return Err(CameraError::BelowMinAltitude {
            altitude_m,
            min_altitude_m: camera.min_altitude_m,
        });
    }
    if let Some(last) = last_tick {
        let next_tick = last.saturating_add(camera.interval_ticks());
        if tick < next_tick {
            return Err(CameraError::TooSoon {
                last_tick: last,
                next_tick,
            });
        }
    }
    Ok(())
}

/// Why bytes are not a picture report.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReportError {
    /// The frame does not start with [`REPORT_TAG`]: it is some behaviour's message.
    #[error("not a picture report (no report tag)")]
    NotAReport,
    /// The tag is there but the ids that follow do not decode.
    #[error("malformed picture report: {0}")]
    Malformed(String),
    /// The report or its note could not be encoded.
    #[error("cannot encode the picture report: {0}")]
    Encode(String),
}

/// True when `bytes` is a picture report frame (it starts with [`REPORT_TAG`]).
pub fn is_report(bytes: &[u8]) -> bool {
    bytes.starts_with(&REPORT_TAG)
}

/// A report frame: the tag, `report` (postcard), then `note` (postcard), the sender's own
/// words about the pictures, which the world never reads.
pub fn encode_report<N: Serialize + ?Sized>(
    report: &PictureReport,
    note: &N,
) -> Result<Vec<u8>, ReportError> {
    let mut bytes = REPORT_TAG.to_vec();
    let encode = |e: postcard::Error| ReportError::Encode(e.to_string());
    bytes = postcard::to_extend(report, bytes).map_err(encode)?;
    postcard::to_extend(note, bytes).map_err(encode)
}

/// A report frame whose note is already encoded: the tag, `report` (postcard), then
/// `note` as it is (a JSON note, as Python agents write them).
pub fn encode_report_with_note_bytes(
    report: &PictureReport,
    note: &[u8],
) -> Result<Vec<u8>, ReportError> {
    let bytes = REPORT_TAG.to_vec();
    let mut bytes = postcard::to_extend(report, bytes)
        .map_err(|e: postcard::Error| ReportError::Encode(e.to_string()))?;
    bytes.extend_from_slice(note);
    Ok(bytes)
}

/// The report in a report frame, and the note's bytes after it.
pub fn decode_report(bytes: &[u8]) -> Result<(PictureReport, &[u8]), ReportError> {
    let body = bytes
        .strip_prefix(&REPORT_TAG)
        .ok_or(ReportError::NotAReport)?;
    postcard::take_from_bytes::<PictureReport>(body)
        .map_err(|e| ReportError::Malformed(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_round_trips_with_its_note_and_is_told_from_messages() {
        let report = PictureReport {
            ids: vec![
                PictureId { agent: 3, seq: 1 },
                PictureId {
                    agent: 70_000,
                    seq: 200,
                },
            ],
        };
        let bytes = encode_report(&report, &[1.5f32, 2.0, 8.0]).unwrap();
        // Tag, count, (3, 1), (70000 in three varint bytes, 200 in two), then the note.
        assert_eq!(&bytes[..7], &[0xFF, b'P', b'R', 1, 2, 3, 1]);
        assert!(is_report(&bytes));
        let (back, note) = decode_report(&bytes).unwrap();
        assert_eq!(back, report);
        assert_eq!(
            postcard::from_bytes::<[f32; 3]>(note).unwrap(),
            [1.5, 2.0, 8.0]
        );
        assert_eq!(decode_report(&[1, 2, 3]), Err(ReportError::NotAReport));
        assert!(matches!(
            decode_report(&[0xFF, b'P', b'R', 1, 5]),
            Err(ReportError::Malformed(_))
        ));
        // A report with nothing to say has no note bytes.
        let bare = encode_report(&PictureReport::default(), &()).unwrap();
        assert_eq!(bare, vec![0xFF, b'P', b'R', 1, 0]);
    }

    #[test]
    fn the_camera_refuses_low_non_finite_and_too_frequent_pictures() {
        let camera = CameraSpec {
            interval_s: 1.0,
            min_altitude_m: 2.0,
            ..CameraSpec::default()
        };
        assert_eq!(check(&camera, 0, 5.0, None), Ok(()));
        assert!(matches!(
            check(&camera, 0, 1.0, None),
            Err(CameraError::BelowMinAltitude { .. })
        ));
        assert!(check(&camera, 0, f64::NAN, None).is_err());
        assert!(check(&camera, 0, f64::INFINITY, None).is_err());
        assert_eq!(
            check(&camera, 799, 5.0, Some(400)),
            Err(CameraError::TooSoon {
                last_tick: 400,
                next_tick: 800
            })
        );
        assert_eq!(check(&camera, 800, 5.0, Some(400)), Ok(()));
    }
}
