//! The Foxglove WebSocket protocol v1 (subprotocol `foxglove.websocket.v1`), the part a
//! read-only server speaks: server info, advertise, status and the binary message-data
//! and time frames it sends, and the subscribe and unsubscribe requests it takes.
//! Anything else a client sends gets an error status, never a dropped connection.

use serde::Deserialize;

/// The WebSocket subprotocol of the Foxglove protocol v1.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Binary opcode of a message-data frame.
const OP_MESSAGE_DATA: u8 = 0x01;
/// Binary opcode of a time frame.
const OP_TIME: u8 = 0x02;

/// One channel of the announcement, as a client is told it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Its id, the world's channel number.
    pub id: u16,
    /// Its topic (`/tf`, `/uav/3/state`, ...).
    pub topic: String,
    /// Its schema's name (`foxglove.FrameTransforms`).
    pub schema_name: String,
    /// Its schema, a JSON schema.
    pub schema: String,
}

/// Why the world's announcement could not be read.
#[derive(Debug, thiserror::Error)]
pub enum AnnouncementError {
    /// Not the JSON the world writes.
    #[error("the world's announcement is not valid: {0}")]
    Json(#[from] serde_json::Error),
    /// A channel names a schema the announcement lacks.
    #[error("channel {channel} names schema {schema}, which the announcement lacks")]
    UnknownSchema {
        /// The channel's id.
        channel: u16,
        /// The schema id it names.
        schema: u16,
    },
}

#[derive(Deserialize)]
struct Announcement {
    schemas: Vec<AnnouncedSchema>,
    channels: Vec<AnnouncedChannel>,
}

#[derive(Deserialize)]
struct AnnouncedSchema {
    id: u16,
    name: String,
    data: String,
}

#[derive(Deserialize)]
struct AnnouncedChannel {
    id: u16,
    topic: String,
    schema_id: u16,
}

/// The channels of the world's announcement (its JSON, `protocol::live_feed`'s `Announce`
/// record).
pub fn parse_announcement(json: &[u8]) -> Result<Vec<Channel>, AnnouncementError> {
    let a: Announcement = serde_json::from_slice(json)?;
    a.channels
        .into_iter()
        .map(|c| {
            let schema = a.schemas.iter().find(|s| s.id == c.schema_id).ok_or(
                AnnouncementError::UnknownSchema {
                    channel: c.id,
                    schema: c.schema_id,
                },
            )?;
            Ok(Channel {
                id: c.id,
                topic: c.topic,
                schema_name: schema.name.clone(),
                schema: schema.data.clone(),
            })
        })
        .collect()
}

/// The server-info message: the relay's name, the `time` capability (the simulated clock),
/// and the run as metadata.
pub fn server_info(run: &str) -> String {
    serde_json::json!({
        "op": "serverInfo",
        "name": format!("uavsim {}", env!("CARGO_PKG_VERSION")),
        "capabilities": ["time"],
        "supportedEncodings": [],
        "metadata": { "run": run },
        "sessionId": run,
    })
    .to_string()
}

/// The advertise message of `channels`.
pub fn advertise(channels: &[Channel]) -> String {
    let channels: Vec<serde_json::Value> = channels
        .iter()
        .map(|c| {
            serde_json::json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": "json",
                "schemaName": c.schema_name,
                "schema": c.schema,
                "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    serde_json::json!({ "op": "advertise", "channels": channels }).to_string()
}

/// How loud a status message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// For the record.
    Info = 0,
    /// Something was lost (messages dropped).
    Warning = 1,
    /// A request was refused.
    Error = 2,
}

/// A status message.
pub fn status(level: Level, message: &str) -> String {
    serde_json::json!({ "op": "status", "level": level as u8, "message": message }).to_string()
}

/// A message-data frame: `payload` for subscription `subscription` at `time_ns`.
pub fn message_data(subscription: u32, time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(13 + payload.len());
    frame.push(OP_MESSAGE_DATA);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&time_ns.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

/// A time frame: the simulated time now, ns.
pub fn time(time_ns: u64) -> Vec<u8> {
    let mut frame = Vec::with_capacity(9);
    frame.push(OP_TIME);
    frame.extend_from_slice(&time_ns.to_le_bytes());
    frame
}

/// What a client asked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientRequest {
    /// Stream these channels: (subscription id, channel id).
    Subscribe(Vec<(u32, u16)>),
    /// Stop these subscriptions.
    Unsubscribe(Vec<u32>),
}

/// Why a client's message was refused (it gets an error status with the text).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RequestError {
    /// Not JSON, or not the fields of its op.
    #[error("cannot read the request: {0}")]
    Malformed(String),
    /// An op this server does not offer (it is read-only: no publishing, parameters,
    /// services or assets).
    #[error("'{0}' is not supported: this server only streams the run (subscribe, unsubscribe)")]
    Unsupported(String),
    /// A binary message (client publishing or service calls, not offered).
    #[error("binary messages are not supported: this server only streams the run")]
    Binary,
}

#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
enum Incoming {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    Unsubscribe {
        #[serde(rename = "subscriptionIds")]
        subscription_ids: Vec<u32>,
    },
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Subscription {
    id: u32,
    channel_id: u16,
}

/// Reads a client's text message.
pub fn parse_request(text: &str) -> Result<ClientRequest, RequestError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| RequestError::Malformed(e.to_string()))?;
    let op = value
        .get("op")
        .and_then(serde_json::Value::as_str)
        .ok_or_else(|| RequestError::Malformed("no string field 'op'".into()))?
        .to_string();
    if op != "subscribe" && op != "unsubscribe" {
        return Err(RequestError::Unsupported(op));
    }
    match serde_json::from_value(value).map_err(|e| RequestError::Malformed(e.to_string()))? {
        Incoming::Subscribe { subscriptions } => Ok(ClientRequest::Subscribe(
            subscriptions
                .into_iter()
                .map(|s| (s.id, s.channel_id))
                .collect(),
        )),
        Incoming::Unsubscribe { subscription_ids } => {
            Ok(ClientRequest::Unsubscribe(subscription_ids))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_follow_the_spec_layout() {
        let f = message_data(0x0102_0304, 0x1122_3344_5566_7788, b"{}");
        assert_eq!(f[0], 1);
        assert_eq!(&f[1..5], &[4, 3, 2, 1]);
        assert_eq!(&f[5..13], &[0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11]);
        assert_eq!(&f[13..], b"{}");
        assert_eq!(time(5), vec![2, 5, 0, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn requests_are_read_and_bad_ones_refused_with_a_reason() {
        assert_eq!(
            parse_request(
                r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":7,"channelId":1}]}"#
            ),
            Ok(ClientRequest::Subscribe(vec![(0, 3), (7, 1)]))
        );
        assert_eq!(
            parse_request(r#"{"op":"unsubscribe","subscriptionIds":[0]}"#),
            Ok(ClientRequest::Unsubscribe(vec![0]))
        );
        assert_eq!(
            parse_request(r#"{"op":"getParameters","parameterNames":[]}"#),
            Err(RequestError::Unsupported("getParameters".into()))
        );
        for bad in [
            "not json",
            "{}",
            r#"{"op":7}"#,
            r#"{"op":"subscribe"}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":0}]}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":70000}]}"#,
        ] {
            assert!(
                matches!(parse_request(bad), Err(RequestError::Malformed(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn an_announcement_gives_each_channel_its_schema() {
        let json =
            br#"{"schemas":[{"id":1,"name":"foxglove.Log","encoding":"jsonschema","data":"{}"}],
            "channels":[{"id":0,"topic":"/events","encoding":"json","schema_id":1}]}"#;
        let channels = parse_announcement(json).unwrap();
        assert_eq!(
            channels,
            vec![Channel {
                id: 0,
                topic: "/events".into(),
                schema_name: "foxglove.Log".into(),
                schema: "{}".into(),
            }]
        );
        let orphan =
            br#"{"schemas":[],"channels":[{"id":4,"topic":"/x","encoding":"json","schema_id":2}]}"#;
        assert!(matches!(
            parse_announcement(orphan),
            Err(AnnouncementError::UnknownSchema {
                channel: 4,
                schema: 2
            })
        ));
    }
}
