//! One WebSocket client: its handshake, its subscriptions, and its bounded queue. Each
//! client has a thread of its own, so a client that stops reading blocks only that thread;
//! the feed's thread never waits for it ([`crate::clients::Clients::broadcast`] drops what
//! a full queue cannot take, and counts it).

use crate::clients::{Client, Clients, Outgoing};
use crate::wire::{self, ClientRequest, Level};
use std::collections::HashMap;
use std::io::ErrorKind;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

/// How long a new connection may take over its handshake.
const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a look at the socket for requests waits.
const READ_SLICE: Duration = Duration::from_millis(1);
/// How long the thread waits for the queue before it looks at the socket again.
const QUEUE_SLICE: Duration = Duration::from_millis(20);
/// Queued items sent between two looks at the socket for requests.
const SEND_BURST: usize = 512;
/// The largest message a client may send (subscriptions of every channel fit easily).
const MAX_CLIENT_MESSAGE_BYTES: usize = 1 << 20;
/// The kernel's send buffer of a client's socket. Fixed, not grown by the kernel (up to
/// 4 MiB on Linux), so that what a slow client has not taken waits in its queue, where it
/// is bounded and counted: 1 MiB is 200 ms of a 1000-UAV run at 10 Hz.
const SOCKET_SEND_BUFFER_BYTES: libc::c_int = 1 << 20;
/// The least time between two warnings about dropped messages.
const DROP_WARNING_EVERY: Duration = Duration::from_secs(1);

/// Serves the client on `stream` until it leaves or the run ends.
pub(crate) fn serve(stream: TcpStream, clients: Arc<Clients>) {
    let peer = stream
        .peer_addr()
        .map_or_else(|_| "a client".to_string(), |a| a.to_string());
    match handshake(stream, &clients) {
        Ok(ws) => {
            log::info!("Foxglove client {peer} connected");
            let mut session = Session::new(ws, clients);
            let why = session.run();
            log::info!("Foxglove client {peer} left ({why})");
        }
        Err(why) => log::warn!("Foxglove client {peer} refused: {why}"),
    }
}

/// The WebSocket handshake: the client must offer [`wire::SUBPROTOCOL`], and a place must
/// be free.
fn handshake(stream: TcpStream, clients: &Clients) -> Result<WebSocket<TcpStream>, String> {
    stream
        .set_read_timeout(Some(HANDSHAKE_TIMEOUT))
        .map_err(|e| e.to_string())?;
    let _ = stream.set_nodelay(true);
    bound_send_buffer(&stream);
    let full = clients.is_full();
    let callback = |request: &Request, mut response: Response| {
        let offered = request
            .headers()
            .get_all("Sec-WebSocket-Protocol")
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(','))
            .any(|p| p.trim() == wire::SUBPROTOCOL);
        if !offered {
            return Err(refusal(
                400,
                format!(
                    "this is a Foxglove WebSocket server: offer the subprotocol {}",
                    wire::SUBPROTOCOL
                ),
            ));
        }
        if full {
            return Err(refusal(
                503,
                format!(
                    "this relay serves at most {} clients at once",
                    clients.max()
                ),
            ));
        }
        response.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            tungstenite::http::HeaderValue::from_static(wire::SUBPROTOCOL),
        );
        Ok(response)
    };
    let config = WebSocketConfig::default()
        .max_message_size(Some(MAX_CLIENT_MESSAGE_BYTES))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE_BYTES));
    let ws = tungstenite::accept_hdr_with_config(stream, callback, Some(config))
        .map_err(|e| e.to_string())?;
    ws.get_ref()
        .set_read_timeout(Some(READ_SLICE))
        .map_err(|e| e.to_string())?;
    Ok(ws)
}

/// Fixes the socket's send buffer at [`SOCKET_SEND_BUFFER_BYTES`] (a failure leaves the
/// kernel's, which only holds more).
fn bound_send_buffer(stream: &TcpStream) {
    use std::os::fd::AsRawFd as _;
    let size = SOCKET_SEND_BUFFER_BYTES;
    // SAFETY: setsockopt reads an int of the size given, from a live local.
    unsafe {
        libc::setsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDBUF,
            std::ptr::from_ref(&size).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        );
    }
}

fn refusal(status: u16, text: String) -> ErrorResponse {
    let mut response = ErrorResponse::new(Some(text));
    *response.status_mut() = tungstenite::http::StatusCode::from_u16(status).unwrap_or_default();
    response
}

/// A connected client.
struct Session {
    ws: WebSocket<TcpStream>,
    clients: Arc<Clients>,
    client: Client,
    /// Subscription ids by channel.
    by_channel: HashMap<u16, Vec<u32>>,
    /// Channel by subscription id.
    subscriptions: HashMap<u32, u16>,
    /// The channels advertised to it.
    known_channels: Vec<u16>,
    /// By subscription, the number of the newest message sent to it on subscribing: queued
    /// ones up to it were sent.
    sent_on_subscribe: HashMap<u32, u64>,
    dropped_told: u64,
    last_drop_warning: Option<Instant>,
}

impl Session {
    fn new(ws: WebSocket<TcpStream>, clients: Arc<Clients>) -> Self {
        let client = clients.join();
        Self {
            ws,
            clients,
            client,
            by_channel: HashMap::new(),
            subscriptions: HashMap::new(),
            known_channels: Vec::new(),
            sent_on_subscribe: HashMap::new(),
            dropped_told: 0,
            last_drop_warning: None,
        }
    }

    /// Server info and the channels known so far, then requests and the queue in turn;
    /// returns why it ended.
    fn run(&mut self) -> String {
        let info = wire::server_info(self.clients.run());
        if let Err(e) = self.ws.send(Message::text(info)) {
            return e.to_string();
        }
        if let Some(channels) = self.clients.channels() {
            self.advertise(&channels);
        }
        loop {
            match self.ws.read() {
                Ok(Message::Text(text)) => self.request(text.as_str()),
                Ok(Message::Binary(_)) => {
                    self.tell(Level::Error, &wire::RequestError::Binary.to_string())
                }
                Ok(Message::Close(_)) => return "closed by the client".into(),
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) => return e.to_string(),
            }
            match self.send_queued() {
                Ok(true) => {}
                Ok(false) => {
                    let _ = self.ws.close(None);
                    let _ = self.ws.flush();
                    return "the run ended".into();
                }
                Err(e) => return e.to_string(),
            }
        }
    }

    /// Carries out a client's request; a bad one gets an error status.
    fn request(&mut self, text: &str) {
        match wire::parse_request(text) {
            Ok(ClientRequest::Subscribe(subs)) => {
                for (id, channel) in subs {
                    if self.subscriptions.contains_key(&id) {
                        self.tell(Level::Error, &format!("subscription id {id} is in use"));
                    } else if !self.known_channels.contains(&channel) {
                        self.tell(
                            Level::Error,
                            &format!("no channel {channel} was advertised"),
                        );
                    } else {
                        self.subscriptions.insert(id, channel);
                        self.by_channel.entry(channel).or_default().push(id);
                        self.client.stats.want(channel, true);
                        self.send_latest(id, channel);
                    }
                }
            }
            Ok(ClientRequest::Unsubscribe(ids)) => {
                for id in ids {
                    self.sent_on_subscribe.remove(&id);
                    if let Some(channel) = self.subscriptions.remove(&id)
                        && let Some(list) = self.by_channel.get_mut(&channel)
                    {
                        list.retain(|&s| s != id);
                        if list.is_empty() {
                            self.client.stats.want(channel, false);
                        }
                    }
                }
            }
            Err(e) => self.tell(Level::Error, &e.to_string()),
        }
    }

    /// The channel's newest message, at once, to a new subscription (the scene, sent once,
    /// is there for a client that joins late).
    fn send_latest(&mut self, subscription: u32, channel: u16) {
        let Some(latest) = self.clients.latest(channel) else {
            return;
        };
        let frame = wire::message_data(subscription, latest.time_ns, &latest.bytes);
        if self.ws.send(Message::binary(frame)).is_ok() {
            self.client.stats.sent.fetch_add(1, Ordering::Relaxed);
            self.sent_on_subscribe.insert(subscription, latest.number);
        }
    }

    fn advertise(&mut self, channels: &[wire::Channel]) {
        self.known_channels = channels.iter().map(|c| c.id).collect();
        let text = wire::advertise(channels);
        let _ = self.ws.send(Message::text(text));
    }

    /// A status message to the client (it may ignore it).
    fn tell(&mut self, level: Level, text: &str) {
        let _ = self.ws.send(Message::text(wire::status(level, text)));
    }

    /// Waits up to [`QUEUE_SLICE`] for the queue, then sends up to [`SEND_BURST`] items;
    /// false once the run ended.
    fn send_queued(&mut self) -> Result<bool, tungstenite::Error> {
        let mut sent = 0;
        while sent < SEND_BURST {
            let next = if sent == 0 {
                self.client.queue.recv_timeout(QUEUE_SLICE).ok()
            } else {
                self.client.queue.try_recv().ok()
            };
            let Some(item) = next else {
                break;
            };
            sent += 1;
            match item {
                Outgoing::Advertise(channels) => self.advertise(&channels),
                Outgoing::Message(m) => {
                    for &sub in self
                        .by_channel
                        .get(&m.channel)
                        .map_or(&[][..], Vec::as_slice)
                    {
                        if self
                            .sent_on_subscribe
                            .get(&sub)
                            .is_some_and(|&n| m.number <= n)
                        {
                            continue;
                        }
                        let frame = wire::message_data(sub, m.time_ns, &m.bytes);
                        self.ws.write(Message::binary(frame))?;
                        self.client.stats.sent.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Outgoing::Time(time_ns) => self.ws.write(Message::binary(wire::time(time_ns)))?,
                Outgoing::End => {
                    self.ws.flush()?;
                    return Ok(false);
                }
            }
        }
        if sent > 0 {
            self.warn_of_drops();
            match self.ws.flush() {
                Ok(()) => {}
                Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => {}
                Err(e) => return Err(e),
            }
        }
        Ok(true)
    }

    /// Tells the client, at most once a second, that its queue overflowed.
    fn warn_of_drops(&mut self) {
        let dropped = self.client.stats.dropped.load(Ordering::Relaxed);
        if dropped > self.dropped_told
            && self
                .last_drop_warning
                .is_none_or(|t| t.elapsed() >= DROP_WARNING_EVERY)
        {
            self.last_drop_warning = Some(Instant::now());
            self.dropped_told = dropped;
            let text = format!(
                "{dropped} messages dropped so far: this client reads more slowly than the run sends"
            );
            self.tell(Level::Warning, &text);
        }
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        self.clients.leave(self.client.id);
    }
}
