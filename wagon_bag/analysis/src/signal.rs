//! The wagon topics a run is made of ([`Signal`]) and the decoding of their CDR messages
//! ([`Decoded`]), with the message structs and parsers the nodes use.

use super::*;

/// The wagon topics a run's rows are made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Signal {
    /// `/wagon/state`: displacement and velocity of every body.
    State,
    /// `/coach/accelerometer`.
    Coach,
    /// `/bogie/accelerometer`.
    Bogie,
    /// `/actuator/force`: the force applied.
    Force,
    /// `/actuator/force_command`: the controller's command (none in a passive run).
    Command,
    /// `/track/irregularity`: the rail heights.
    Rails,
}

impl Signal {
    pub const ALL: [Signal; 6] = [
        Signal::State,
        Signal::Coach,
        Signal::Bogie,
        Signal::Force,
        Signal::Command,
        Signal::Rails,
    ];

    /// The topic (name, type) of the signal.
    pub fn topic(self) -> TopicInfo {
        match self {
            Signal::State => topics::WAGON_STATE.info(),
            Signal::Coach => topics::COACH_ACCELEROMETER.info(),
            Signal::Bogie => topics::BOGIE_ACCELEROMETER.info(),
            Signal::Force => topics::ACTUATOR_FORCE.info(),
            Signal::Command => topics::ACTUATOR_FORCE_COMMAND.info(),
            Signal::Rails => topics::TRACK_IRREGULARITY.info(),
        }
    }

    /// The signal of a topic name.
    pub fn of_topic(name: &str) -> Option<Signal> {
        Signal::ALL.into_iter().find(|s| s.topic().name == name)
    }

    /// Whether the figures need it (the others only fill CSV columns).
    pub fn needed_for_figures(self) -> bool {
        matches!(self, Signal::State | Signal::Coach | Signal::Bogie)
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

/// A decoded sample of one signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value {
    State([f64; 6], [f64; 6]),
    Scalar(f64),
    Rails([f64; 4]),
    /// Only the stamp was read (a signal the figures do not use, when no CSV is written).
    StampOnly,
}

/// A message of a wagon topic decoded for an [`Assembler`] (on any thread), or why it was refused;
/// nothing for other topics.
pub struct Decoded(pub(crate) Option<(Signal, DecodeResult)>);

/// (stamp ns, value) of a decoded message, or why it was refused.
pub(crate) type DecodeResult = std::result::Result<(u64, Value), String>;

impl Decoded {
    /// Decodes `data` (CDR with its header) of `topic`.
    pub fn new(topic: &str, data: &[u8]) -> Decoded {
        Decoded(Signal::of_topic(topic).map(|signal| (signal, decode(signal, data))))
    }

    /// As [`Decoded::new`], but of a signal the figures do not use only the header's stamp is
    /// read (its steps are still counted and checked): for an analysis that writes no CSV, where
    /// decoding the rail heights and forces was a third of the time.
    pub fn for_figures(topic: &str, data: &[u8]) -> Decoded {
        Decoded(Signal::of_topic(topic).map(|signal| {
            let decoded = if signal.needed_for_figures() {
                decode(signal, data)
            } else {
                decode_stamp(signal, data).map(|s| (s, Value::StampOnly))
            };
            (signal, decoded)
        }))
    }
}

/// The stamp (ns) of a message whose type starts with a `std_msgs/Header` (all the wagon topics
/// but `/clock`), from the first 8 bytes of its CDR body, refused as the full parsers refuse it.
pub(crate) fn decode_stamp(signal: Signal, data: &[u8]) -> std::result::Result<u64, String> {
    let name = signal.topic().name;
    let endian = wagon_msgs::cdr::cdr_endian(data).map_err(|e| format!("{name}: {e}"))?;
    let body = data
        .get(4..12)
        .ok_or_else(|| format!("{name}: CDR: the message ends before its stamp"))?;
    let (sec, nanosec) = match endian {
        wagon_msgs::cdr::CdrEndian::Little => (
            i32::from_le_bytes(body[..4].try_into().expect("4 bytes")),
            u32::from_le_bytes(body[4..].try_into().expect("4 bytes")),
        ),
        wagon_msgs::cdr::CdrEndian::Big => (
            i32::from_be_bytes(body[..4].try_into().expect("4 bytes")),
            u32::from_be_bytes(body[4..].try_into().expect("4 bytes")),
        ),
    };
    let header = wagon_msgs::msg::Header::new(wagon_msgs::msg::Time { sec, nanosec }, "");
    wire::stamp_ns(name, &header).map_err(|e| e.to_string())
}

/// Decodes a serialized message (CDR with its header) of `signal` into (stamp ns, value), with
/// the parsers the nodes use; the error says why the message was refused.
pub(crate) fn decode(signal: Signal, data: &[u8]) -> std::result::Result<(u64, Value), String> {
    let cdr = |e: wagon_msgs::cdr::CdrError| format!("{}: {e}", signal.topic().name);
    let wire = |e: wire::WireError| e.to_string();
    Ok(match signal {
        Signal::State => {
            let m: JointState = wagon_msgs::cdr::deserialize(data).map_err(cdr)?;
            let (s, x, v) = wire::parse_wagon_state(&m).map_err(wire)?;
            (s, Value::State(x, v))
        }
        Signal::Coach | Signal::Bogie => {
            let name = signal.topic().name;
            let m: Imu = wagon_msgs::cdr::deserialize(data).map_err(cdr)?;
            let (s, a) = wire::parse_accelerometer(name, &m).map_err(wire)?;
            (s, Value::Scalar(a))
        }
        Signal::Force | Signal::Command => {
            let name = signal.topic().name;
            let m: WrenchStamped = wagon_msgs::cdr::deserialize(data).map_err(cdr)?;
            let (s, f) = wire::parse_force(name, &m).map_err(wire)?;
            (s, Value::Scalar(f))
        }
        Signal::Rails => {
            let m: JointState = wagon_msgs::cdr::deserialize(data).map_err(cdr)?;
            let (s, h) = wire::parse_rail_heights(&m).map_err(wire)?;
            (s, Value::Rails(h))
        }
    })
}
