//! What the flock's UAVs and its base station say to each other (postcard on the radio).
//! Pictures travel to the base station as picture reports ([`model::camera`]), with a
//! [`ReportNote`]; the world scores those by id and never reads anything here.

use model::camera::PictureId;
use serde::{Deserialize, Serialize};

/// The flock's messages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FlockMessage {
    /// UAV to UAV, short range, every heartbeat period.
    Heartbeat(Heartbeat),
    /// Base station to one UAV: the pictures it now holds.
    Ack {
        /// Their ids.
        ids: Vec<PictureId>,
    },
    /// Base station to every UAV: which cells of an area it holds pictures of.
    Confirmed {
        /// Index of the area in the mission.
        area: u32,
        /// First cell of this chunk.
        first_cell: u32,
        /// One bit per cell from `first_cell`, least significant bit first.
        bits: Vec<u8>,
    },
}

/// The note of a UAV's picture report: where it says each picture was taken, in the report's
/// order, m. The base station works out which cells it holds from it.
pub type ReportNote = Vec<[f32; 3]>;

/// A picture as the flock knows it: its id, when and from where it was taken; the cells
/// follow from the camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Picture {
    /// The id the camera gave it.
    pub id: PictureId,
    /// The tick it was taken at.
    pub tick: u64,
    /// The camera's position, m.
    pub position_m: [f32; 3],
}

/// A flock member's heartbeat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// Where the sender is, m.
    pub position_m: [f32; 3],
    /// Its last pictures (the newest last), so that the flock knows what it has swept.
    pub pictures: Vec<Picture>,
    /// Set when the sender leads: the flock's plan.
    pub lead: Option<Lead>,
}

/// What a leader tells the flock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lead {
    /// The members, in formation order across the lane.
    pub members: Vec<u32>,
    /// Where the flock's centre should be now, m (x, y).
    pub centre_m: [f32; 2],
    /// The area whose frame the formation lines up with.
    pub area: u32,
    /// True once every area is covered: members hold their place.
    pub done: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::camera::{PictureReport, encode_report};

    #[test]
    fn messages_fit_a_frame() {
        let picture = |seq| Picture {
            id: PictureId { agent: 12, seq },
            tick: 40_000,
            position_m: [1.0; 3],
        };
        let heartbeat = FlockMessage::Heartbeat(Heartbeat {
            position_m: [1.0, 2.0, 3.0],
            pictures: vec![picture(100), picture(101)],
            lead: Some(Lead {
                members: (1..=12).collect(),
                centre_m: [0.0; 2],
                area: 0,
                done: false,
            }),
        });
        assert!(postcard::to_allocvec(&heartbeat).unwrap().len() < 128);
        // Ten pictures a report fit the default frame limit of 256 bytes.
        let report = PictureReport {
            ids: (0..10)
                .map(|k| PictureId {
                    agent: 12,
                    seq: 60_000 + k,
                })
                .collect(),
        };
        let note: ReportNote = vec![[1.0; 3]; 10];
        assert!(encode_report(&report, &note).unwrap().len() <= 220);
    }
}
