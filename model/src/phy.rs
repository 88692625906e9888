//! The radio's physical layer under the `logDistance` propagation model: each channel's link
//! budget, its packet-error curve and its share of the air. The radio process's `propagation`
//! and `air` modules compute with these; the mission's `[Radio]` section sets them.
//!
//! The defaults and where each figure comes from:
//! - short range: an IEEE 802.15.4 radio at 2.4 GHz (O-QPSK, 250 kbit/s, the standard's
//!   minimum sensitivity of −85 dBm, IEEE 802.15.4-2006 §6.5.3.3; a CC2420-class part reaches
//!   −95 dBm, which is the default), 0 dBm out, the log-distance law with ns-3's default
//!   exponent of 3 (`LogDistancePropagationLossModel`) and the free-space loss at 1 m at
//!   2.4 GHz, 20·log10(4π·1 m/λ) = 40.05 dB, as reference;
//! - long range: a SiK telemetry radio at 915 MHz (its default air rate 64 kbit/s and 20 dBm,
//!   ArduPilot's SiK documentation), GFSK taken as non-coherent FSK, free-space exponent 2
//!   with the free-space loss at 1 m at 915 MHz, 31.67 dB;
//! - shadowing: log-normal with σ = 4 dB short range (Rappaport, *Wireless Communications*,
//!   §4.9.2: 4 to 12 dB measured; the low end for links mostly in the open) and 2 dB to the
//!   sky; the noise floor is the thermal noise of the channel's bandwidth (−174 dBm/Hz) plus a
//!   receiver noise figure.

use serde::{Deserialize, Serialize};

/// How bits error at a signal-to-interference-and-noise ratio: the curve from SINR (linear,
/// over the receiver's noise floor and any interference) to bit error rate. O-QPSK takes the
/// SINR itself, as ns-3's `LrWpanErrorModel` does; BPSK and FSK take Eb/N0, the SINR times
/// the bandwidth over the bit rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Modulation {
    /// IEEE 802.15.4 2.4 GHz O-QPSK with DSSS: BER = (8/15)·(1/16)·Σ_{k=2}^{16} (−1)^k·C(16,k)·
    /// exp(20·SINR·(1/k − 1)) (IEEE 802.15.4-2006, Annex E.4.1.8).
    Oqpsk,
    /// Coherent BPSK: BER = Q(√(2·Eb/N0)) (Proakis, *Digital Communications*, eq. 4.2-7),
    /// Eb/N0 = SINR · bandwidth / bit rate.
    Bpsk,
    /// Non-coherent binary FSK: BER = ½·exp(−Eb/N0 / 2) (Proakis, eq. 4.5-44), Eb/N0 as for
    /// BPSK.
    Fsk,
}

impl Modulation {
    /// The name used in mission files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Oqpsk => "oqpsk",
            Self::Bpsk => "bpsk",
            Self::Fsk => "fsk",
        }
    }
}

/// One channel's link budget, error curve and air under `logDistance`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelPhy {
    /// Transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Distance of the reference loss, m; closer links lose just the reference loss.
    pub reference_distance_m: f64,
    /// Path loss at the reference distance, dB.
    pub reference_loss_db: f64,
    /// Path-loss exponent: the loss grows by 10·n dB a decade of distance.
    pub path_loss_exponent: f64,
    /// Standard deviation of the log-normal shadowing, dB (0: none).
    pub shadowing_sigma_db: f64,
    /// Time over which a link's shadowing changes to a new independent value, s.
    pub shadowing_coherence_s: f64,
    /// Weakest signal the receiver can lock on to, dBm.
    pub sensitivity_dbm: f64,
    /// Receiver noise floor (thermal noise of the bandwidth plus the noise figure), dBm.
    pub noise_floor_dbm: f64,
    /// The receiver's noise bandwidth, Hz: the BPSK and FSK curves take Eb/N0 = SINR · B/R.
    pub bandwidth_hz: f64,
    /// The packet-error curve.
    pub modulation: Modulation,
    /// Bits a second on the air; `None` leaves the channel without a capacity (frames take no
    /// airtime, never queue and never collide).
    pub bit_rate_bps: Option<f64>,
    /// Bytes each frame carries on the air beyond the message (preamble, headers, checksum).
    pub overhead_bytes: u32,
    /// Frames a transmitter holds waiting for the air beyond the one it sends; more are
    /// dropped and counted.
    pub queue_frames: u32,
    /// Length of one backoff slot, s.
    pub backoff_slot_s: f64,
    /// First backoff exponent: before it senses the channel a frame waits a random
    /// 0..2^BE − 1 slots.
    pub backoff_exponent: u32,
    /// Largest backoff exponent: each time the channel is found busy BE grows by one, up to
    /// this.
    pub max_backoff_exponent: u32,
    /// Times a frame may find the channel busy before it is dropped (a channel access
    /// failure).
    pub max_backoffs: u32,
    /// True: a transmitter senses the channel after its backoff and backs off again while it
    /// hears a frame (CSMA-CA); false: it sends after its backoff whatever is on air (ALOHA).
    pub carrier_sense: bool,
    /// The channel is busy for a transmitter that receives a frame at or above this, dBm.
    pub cca_threshold_dbm: f64,
    /// A frame reaches its radio at a uniformly random time up to this after the start of
    /// the tick it was sent in, s: independent radios' clocks are not aligned with the
    /// simulation's ticks (without it every frame of a tick would sense the channel at the
    /// same instants).
    pub ready_jitter_s: f64,
    /// Time from sensing the channel idle to being on air (the receive-to-transmit
    /// turnaround), s: frames that sense within it of each other both go, and collide.
    pub turnaround_s: f64,
    /// A frame overlapping others at a receiver survives when its power exceeds the noise and
    /// the overlapping frames' power together by this, dB (the capture threshold).
    pub capture_threshold_db: f64,
    /// Extra loss of a link whose line of sight terrain or an obstacle blocks, dB.
    pub blocked_loss_db: f64,
}

impl ChannelPhy {
    /// The short-range default: an IEEE 802.15.4 radio at 2.4 GHz (see the module).
    pub fn short_range() -> Self {
        Self {
            tx_power_dbm: 0.0,
            reference_distance_m: 1.0,
            reference_loss_db: 40.05,
            path_loss_exponent: 3.0,
            shadowing_sigma_db: 4.0,
            shadowing_coherence_s: 1.0,
            sensitivity_dbm: -95.0,
            // −174 dBm/Hz over 2 MHz is −111 dBm; a 10 dB noise figure.
            noise_floor_dbm: -101.0,
            bandwidth_hz: 2e6,
            modulation: Modulation::Oqpsk,
            bit_rate_bps: Some(250_000.0),
            // PHY: 4 bytes preamble, 1 start-of-frame, 1 length; MAC: 2 frame control,
            // 1 sequence, 2 PAN id, 2 + 2 short addresses, 2 checksum.
            overhead_bytes: 17,
            queue_frames: 8,
            // 802.15.4's unslotted CSMA-CA (IEEE 802.15.4-2006 §7.5.1.4): the unit backoff
            // period of 20 symbols at 62.5 ksymbol/s, macMinBE 3, macMaxBE 5,
            // macMaxCSMABackoffs 4; its energy-detection threshold at most 10 dB above the
            // sensitivity (§6.9.9); aTurnaroundTime, 12 symbols.
            backoff_slot_s: 320e-6,
            backoff_exponent: 3,
            max_backoff_exponent: 5,
            max_backoffs: 4,
            carrier_sense: true,
            cca_threshold_dbm: -85.0,
            ready_jitter_s: 320e-6,
            turnaround_s: 192e-6,
            // A common capture threshold for narrow-band receivers (ns-3's simple
            // interference models use 4 to 10 dB).
            capture_threshold_db: 6.0,
            // A building's outer wall at 2.4 GHz (ITU-R P.2040 measurements: 10 to 20 dB);
            // terrain blocks at least as much.
            blocked_loss_db: 20.0,
        }
    }

    /// The long-range default: a SiK telemetry radio at 915 MHz (see the module).
    pub fn long_range() -> Self {
        Self {
            tx_power_dbm: 20.0,
            reference_distance_m: 1.0,
            reference_loss_db: 31.67,
            path_loss_exponent: 2.0,
            shadowing_sigma_db: 2.0,
            shadowing_coherence_s: 2.0,
            // The RFM22B's sensitivity near 64 kbit/s.
            sensitivity_dbm: -105.0,
            // −174 dBm/Hz over 200 kHz is −121 dBm; an 8 dB noise figure.
            noise_floor_dbm: -113.0,
            bandwidth_hz: 200e3,
            modulation: Modulation::Fsk,
            bit_rate_bps: Some(64_000.0),
            // Preamble 5, sync 2, header 4, checksum 2 (the RFM22B packet handler).
            overhead_bytes: 13,
            queue_frames: 8,
            // The same CSMA-CA on a slower channel: a slot of a few bytes' airtime.
            backoff_slot_s: 1e-3,
            backoff_exponent: 3,
            max_backoff_exponent: 5,
            max_backoffs: 4,
            carrier_sense: true,
            cca_threshold_dbm: -95.0,
            ready_jitter_s: 1e-3,
            turnaround_s: 500e-6,
            capture_threshold_db: 6.0,
            blocked_loss_db: 20.0,
        }
    }
}

/// The `logDistance` model's settings: one [`ChannelPhy`] a channel, and whether terrain and
/// obstacles block the line of sight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogDistanceParams {
    /// The short-range channel between UAVs.
    pub short: ChannelPhy,
    /// The long-range channel to and from the base station.
    pub long: ChannelPhy,
    /// True: a link whose segment crosses the terrain or an obstacle loses its channel's
    /// `blocked_loss_db`.
    pub line_of_sight: bool,
}

impl Default for LogDistanceParams {
    /// [`ChannelPhy::short_range`], [`ChannelPhy::long_range`], line of sight on.
    fn default() -> Self {
        Self {
            short: ChannelPhy::short_range(),
            long: ChannelPhy::long_range(),
            line_of_sight: true,
        }
    }
}
