//! `wagon_bag analyze`: the figures of a recorded wagon run, from the bag alone.
//!
//! A bag of this project's topics (`/wagon/state`, `/coach/accelerometer`, `/bogie/accelerometer`,
//! `/actuator/force`, `/actuator/force_command`, `/track/irregularity`; as `wagon run` records them,
//! or as `ros2 bag record` does) is decoded with the message structs of `wagon_ros` and the same
//! parsers the nodes use (`wagon_msgs::wire`), its samples are aligned by their header stamps (sim
//! time, one row per control step), and the figures are those of `ride_comfort::report` — the ones
//! `wagon simulate` prints, computed by the same code from the same series. So for a run recorded
//! by `wagon run`, `analyze` gives `wagon simulate`'s numbers bit for bit.
//!
//! * [`AnalyzeArgs`] / [`run`]: the command (`BAG [--compare OTHER_BAG] [--plot DIR] [--csv DIR]
//!   [--settle-after S] [--band M] [--json]`).
//! * [`BagRun`]: a bag opened as a wagon run: its [`RunInfo`] (from `metadata.yaml` `custom_data`,
//!   which `wagon run` writes), its control period and the topics it has; [`BagRun::read`] gives
//!   the [`RunData`].
//! * [`Assembler`]: turns serialized messages, in the order they arrived, into rows; used for a
//!   bag and by `wagon run --no-record` for the live messages, so there is one decode path.
//!
//! # Alignment
//!
//! Each topic's messages arrive in stamp order (one reliable writer), the topics interleaved.
//! The row of stamp *s* is complete once every topic the run has has delivered a stamp after *s*
//! (or the input ended): only the rows in between are held, so memory stays small whatever the
//! length of the run, apart from the coach and bogie series the figures need (7 values per step).
//! A step without a message of a topic is counted (and named) as missing; the figures need every
//! step of `/wagon/state` and both accelerometers.
//!
//! # Metadata
//!
//! `custom_data` keys ([`RunInfo::to_custom_data`]): `scenario`, `run`, `coupling`,
//! `settle_after`, `settling_band`, `control_period`, `physics_step`, `duration` (numbers printed
//! round-trip exact). Without them the run is named after the bag, the control period is the
//! spacing of the first two `/wagon/state` stamps, and settling is measured from t = 0 within
//! ±0.02 m unless `--settle-after` / `--band` say otherwise.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use ride_comfort::report::{
    improvements, table, BodySignals, RunFigures, TraceCsv, TraceRow, REPORTED_BODIES,
};
use ride_comfort::{ComfortError, RunningComfort, WindowComfort};
use serde_json::json;
use wagon_msgs::msg::{Imu, JointState, WrenchStamped};
use wagon_msgs::topics::{self, TopicInfo, BODY_NAMES};
use wagon_msgs::wire;
use wagon_plant::{BOGIE, COACH};
use wagon_plot::{PlotError, RunSeries};

use wagon_bag::{Bag, BagError, ReadOptions};

/// Default settling band when neither the bag nor `--band` gives one, m (the scenarios' default).
pub const DEFAULT_SETTLING_BAND: f64 = 0.02;

/// `wagon_bag analyze`: the figures of a recorded run.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct AnalyzeArgs {
    /// The bag: a rosbag2 directory (or an .mcap file) of a wagon run.
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// A second bag (e.g. the controlled run) to compare with the first, side by side with the
    /// improvement of this one over BAG in percent.
    #[arg(long, value_name = "OTHER_BAG")]
    pub compare: Option<PathBuf>,
    /// Draw the paper's figures (coach and bogie displacement, velocity and acceleration against
    /// time, coach-acceleration PSD) of the bag(s) as PNG files into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Write each bag's samples as CSV into this directory (`<run>.csv`, the columns of
    /// `wagon simulate --trace-csv`).
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Measure settling times from this sim time on, s (default: the bag's `settle_after`, else 0).
    #[arg(long, value_name = "S")]
    pub settle_after: Option<f64>,
    /// Half-width of the settling band, m (default: the bag's `settling_band`, else 0.02).
    #[arg(long, value_name = "M")]
    pub band: Option<f64>,
    /// Window of the running comfort figures, s: those of the last window of the run, as the
    /// plant's last `/ride/comfort` message has them with the same `comfort_window`.
    #[arg(long, value_name = "S", default_value_t = ride_comfort::DEFAULT_COMFORT_WINDOW_S)]
    pub comfort_window: f64,
    /// Print the figures as JSON (the `runs` and `improvement_percent` of `wagon simulate --json`).
    #[arg(long)]
    pub json: bool,
}

/// Why a bag could not be analysed. Each names the bag and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The bag lacks (or has other types on) the topics the figures need.
    #[error("{path}: not a bag of a wagon run: {detail}", path = path.display())]
    NotAWagonRun {
        path: PathBuf,
        /// The needed topics that are missing or empty.
        missing: Vec<&'static str>,
        detail: String,
    },
    /// The bag's metadata or messages do not give a usable run (bad custom_data, no control
    /// period, steps missing).
    #[error("{path}: {detail}", path = path.display())]
    Invalid { path: PathBuf, detail: String },
    /// The figures cannot be computed from the series.
    #[error("{path}: cannot compute the figures of run `{run}`: {source}", path = path.display())]
    Figures {
        path: PathBuf,
        run: String,
        source: ComfortError,
    },
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("{0}")]
    Usage(String),
}

type Result<T> = std::result::Result<T, AnalyzeError>;

// ---------------------------------------------------------------------------------------------
// Signals
// ---------------------------------------------------------------------------------------------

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

    fn index(self) -> usize {
        self as usize
    }
}

/// A decoded sample of one signal.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Value {
    State([f64; 6], [f64; 6]),
    Scalar(f64),
    Rails([f64; 4]),
    /// Only the stamp was read (a signal the figures do not use, when no CSV is written).
    StampOnly,
}

/// A message of a wagon topic decoded for an [`Assembler`] (on any thread), or why it was refused;
/// nothing for other topics.
pub struct Decoded(Option<(Signal, DecodeResult)>);

/// (stamp ns, value) of a decoded message, or why it was refused.
type DecodeResult = std::result::Result<(u64, Value), String>;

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
fn decode_stamp(signal: Signal, data: &[u8]) -> std::result::Result<u64, String> {
    let name = signal.topic().name;
    let endian = wagon_ros::raw::cdr_endian(data).map_err(|e| format!("{name}: {e}"))?;
    let body = data
        .get(4..12)
        .ok_or_else(|| format!("{name}: CDR: the message ends before its stamp"))?;
    let (sec, nanosec) = match endian {
        wagon_ros::raw::CdrEndian::Little => (
            i32::from_le_bytes(body[..4].try_into().expect("4 bytes")),
            u32::from_le_bytes(body[4..].try_into().expect("4 bytes")),
        ),
        wagon_ros::raw::CdrEndian::Big => (
            i32::from_be_bytes(body[..4].try_into().expect("4 bytes")),
            u32::from_be_bytes(body[4..].try_into().expect("4 bytes")),
        ),
    };
    let header = wagon_msgs::msg::Header::new(wagon_msgs::msg::Time { sec, nanosec }, "");
    wire::stamp_ns(name, &header).map_err(|e| e.to_string())
}

/// Decodes a serialized message (CDR with its header) of `signal` into (stamp ns, value), with
/// the parsers the nodes use; the error says why the message was refused.
fn decode(signal: Signal, data: &[u8]) -> std::result::Result<(u64, Value), String> {
    let cdr = |e: wagon_ros::Error| format!("{}: {e}", signal.topic().name);
    let wire = |e: wire::WireError| e.to_string();
    Ok(match signal {
        Signal::State => {
            let m: JointState = wagon_ros::raw::deserialize(data).map_err(cdr)?;
            let (s, x, v) = wire::parse_wagon_state(&m).map_err(wire)?;
            (s, Value::State(x, v))
        }
        Signal::Coach | Signal::Bogie => {
            let name = signal.topic().name;
            let m: Imu = wagon_ros::raw::deserialize(data).map_err(cdr)?;
            let (s, a) = wire::parse_accelerometer(name, &m).map_err(wire)?;
            (s, Value::Scalar(a))
        }
        Signal::Force | Signal::Command => {
            let name = signal.topic().name;
            let m: WrenchStamped = wagon_ros::raw::deserialize(data).map_err(cdr)?;
            let (s, f) = wire::parse_force(name, &m).map_err(wire)?;
            (s, Value::Scalar(f))
        }
        Signal::Rails => {
            let m: JointState = wagon_ros::raw::deserialize(data).map_err(cdr)?;
            let (s, h) = wire::parse_rail_heights(&m).map_err(wire)?;
            (s, Value::Rails(h))
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Run information (metadata.yaml custom_data)
// ---------------------------------------------------------------------------------------------

/// The `custom_data` keys `wagon run` writes into a bag's `metadata.yaml`.
pub mod keys {
    pub const SCENARIO: &str = "scenario";
    pub const RUN: &str = "run";
    pub const COUPLING: &str = "coupling";
    pub const SETTLE_AFTER: &str = "settle_after";
    pub const SETTLING_BAND: &str = "settling_band";
    pub const CONTROL_PERIOD: &str = "control_period";
    pub const PHYSICS_STEP: &str = "physics_step";
    pub const DURATION: &str = "duration";
}

/// What a bag says about the run it holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunInfo {
    pub scenario: Option<String>,
    /// The run's name (the bag's name when the metadata does not say).
    pub run: String,
    pub coupling: Option<String>,
    /// Settling is measured from this sim time on, s.
    pub settle_after: Option<f64>,
    /// Half-width of the settling band, m.
    pub settling_band: Option<f64>,
    /// Control (sampling) period, s.
    pub control_period: Option<f64>,
    pub physics_step: Option<f64>,
    /// Sim time the run covers, s.
    pub duration: Option<f64>,
}

impl RunInfo {
    /// A run named `run`, nothing else known.
    pub fn named(run: impl Into<String>) -> RunInfo {
        RunInfo {
            run: run.into(),
            ..RunInfo::default()
        }
    }

    /// The entries for `metadata.yaml` `custom_data` (numbers printed round-trip exact).
    pub fn to_custom_data(&self) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        out.insert(keys::RUN.to_owned(), self.run.clone());
        for (k, v) in [
            (keys::SCENARIO, &self.scenario),
            (keys::COUPLING, &self.coupling),
        ] {
            if let Some(v) = v {
                out.insert(k.to_owned(), v.clone());
            }
        }
        for (k, v) in [
            (keys::SETTLE_AFTER, self.settle_after),
            (keys::SETTLING_BAND, self.settling_band),
            (keys::CONTROL_PERIOD, self.control_period),
            (keys::PHYSICS_STEP, self.physics_step),
            (keys::DURATION, self.duration),
        ] {
            if let Some(v) = v {
                out.insert(k.to_owned(), format!("{v:?}"));
            }
        }
        out
    }

    /// From `custom_data`; `fallback_run` names the run when it does not. A number that does not
    /// parse is an error naming its key.
    pub fn from_custom_data(
        data: &BTreeMap<String, String>,
        fallback_run: &str,
    ) -> std::result::Result<RunInfo, String> {
        let text = |k: &str| data.get(k).filter(|v| !v.is_empty()).cloned();
        let number = |k: &str| -> std::result::Result<Option<f64>, String> {
            match data.get(k) {
                None => Ok(None),
                Some(v) => match v.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(Some(x)),
                    _ => Err(format!(
                        "metadata.yaml custom_data `{k}` is `{v}`, not a finite number"
                    )),
                },
            }
        };
        Ok(RunInfo {
            scenario: text(keys::SCENARIO),
            run: text(keys::RUN).unwrap_or_else(|| fallback_run.to_owned()),
            coupling: text(keys::COUPLING),
            settle_after: number(keys::SETTLE_AFTER)?,
            settling_band: number(keys::SETTLING_BAND)?,
            control_period: number(keys::CONTROL_PERIOD)?,
            physics_step: number(keys::PHYSICS_STEP)?,
            duration: number(keys::DURATION)?,
        })
    }

    /// The label of the table's column header: the coupling, else the run's name.
    pub fn coupling_label(&self) -> String {
        self.coupling.clone().unwrap_or_else(|| self.run.clone())
    }
}

/// The control period in whole ns of `seconds`, as `wagon_plant::StepClock` requires it.
pub fn period_ns_of(seconds: f64) -> std::result::Result<u64, String> {
    let ns = (seconds * 1e9).round();
    if !(seconds.is_finite() && seconds > 0.0) || (ns - seconds * 1e9).abs() > 1e-3 || ns < 1.0 {
        return Err(format!(
            "control period {seconds} s is not a positive whole number of nanoseconds"
        ));
    }
    Ok(ns as u64)
}

// ---------------------------------------------------------------------------------------------
// Assembling rows
// ---------------------------------------------------------------------------------------------

/// Examples of refused messages kept for the report.
const EXAMPLES: usize = 3;

#[derive(Debug, Default, Clone, Copy)]
struct Partial {
    values: [Option<Value>; 6],
}

/// What a run's input held of one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalCount {
    pub signal: Signal,
    /// Whether the run has this topic (rows are complete without it otherwise).
    pub expected: bool,
    /// Messages received.
    pub messages: u64,
    /// Steps (between the first and the last row) without a message of it.
    pub missing: u64,
    /// The first such step.
    pub first_missing: Option<u64>,
}

/// Turns the serialized messages of a run, in the order they arrived, into rows (one per control
/// step, aligned by header stamp): the coach and bogie series for the figures and plots, and the
/// CSV rows, written as they complete. See the [module docs](self).
pub struct Assembler {
    info: RunInfo,
    source: PathBuf,
    period_ns: u64,
    expected: [bool; 6],
    last_stamp: [Option<u64>; 6],
    counts: [SignalCount; 6],
    pending: BTreeMap<u64, Partial>,
    last_row: Option<u64>,
    first_row: Option<u64>,
    rows: u64,
    refused: u64,
    refused_examples: Vec<String>,
    duplicates: u64,
    late: u64,
    series: RunSeries,
    csv: Option<TraceCsv>,
}

impl Assembler {
    /// An assembler for a run with control period `period_ns` whose rows are made of `signals`
    /// (messages of other signals are counted but not used), writing rows to `csv` if given.
    /// `source` names the input in errors (the bag, or the live run).
    pub fn new(
        info: RunInfo,
        source: impl Into<PathBuf>,
        period_ns: u64,
        signals: &[Signal],
        csv: Option<TraceCsv>,
    ) -> Assembler {
        let mut expected = [false; 6];
        for s in signals {
            expected[s.index()] = true;
        }
        let counts = Signal::ALL.map(|signal| SignalCount {
            signal,
            expected: expected[signal.index()],
            messages: 0,
            missing: 0,
            first_missing: None,
        });
        Assembler {
            series: RunSeries {
                name: info.run.clone(),
                ..RunSeries::default()
            },
            info,
            source: source.into(),
            period_ns: period_ns.max(1),
            expected,
            last_stamp: [None; 6],
            counts,
            pending: BTreeMap::new(),
            last_row: None,
            first_row: None,
            rows: 0,
            refused: 0,
            refused_examples: Vec::new(),
            duplicates: 0,
            late: 0,
            csv,
        }
    }

    /// Messages of `signal` received so far.
    pub fn messages(&self, signal: Signal) -> u64 {
        self.counts[signal.index()].messages
    }

    /// Rows completed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn refuse(&mut self, why: String) {
        self.refused += 1;
        if self.refused_examples.len() < EXAMPLES {
            self.refused_examples.push(why);
        }
    }

    /// Takes one serialized message (CDR with its encapsulation header) of `topic`; messages of
    /// other topics are ignored. Errors only when a CSV row cannot be written.
    pub fn push(&mut self, topic: &str, data: &[u8]) -> Result<()> {
        self.push_decoded(Decoded::new(topic, data))
    }

    /// As [`Assembler::push`], for a message decoded beforehand (on another thread).
    pub fn push_decoded(&mut self, decoded: Decoded) -> Result<()> {
        let Some((signal, decoded)) = decoded.0 else {
            return Ok(());
        };
        let i = signal.index();
        self.counts[i].messages += 1;
        if !self.expected[i] {
            return Ok(());
        }
        let (stamp, value) = match decoded {
            Ok(v) => v,
            Err(why) => {
                self.refuse(why);
                return Ok(());
            }
        };
        if stamp % self.period_ns != 0 {
            self.refuse(format!(
                "{}: stamp {stamp} ns is not on the control-period grid of {} ns",
                signal.topic().name,
                self.period_ns
            ));
            return Ok(());
        }
        if self.last_row.is_some_and(|r| stamp <= r) {
            self.late += 1;
            return Ok(());
        }
        self.last_stamp[i] = Some(self.last_stamp[i].map_or(stamp, |l| l.max(stamp)));
        let slot = &mut self.pending.entry(stamp).or_default().values[i];
        if slot.is_some() {
            self.duplicates += 1;
        } else {
            *slot = Some(value);
        }
        self.emit_complete()
    }

    /// Emits the rows every expected signal has gone past.
    fn emit_complete(&mut self) -> Result<()> {
        let mut horizon = u64::MAX;
        for (i, &e) in self.expected.iter().enumerate() {
            if e {
                match self.last_stamp[i] {
                    Some(s) => horizon = horizon.min(s),
                    None => return Ok(()),
                }
            }
        }
        while let Some(entry) = self.pending.first_entry() {
            if *entry.key() >= horizon {
                break;
            }
            let (stamp, row) = entry.remove_entry();
            self.emit(stamp, row)?;
        }
        Ok(())
    }

    fn note_missing(&mut self, signal: usize, step: u64, n: u64) {
        let c = &mut self.counts[signal];
        c.missing += n;
        c.first_missing.get_or_insert(step);
    }

    fn emit(&mut self, stamp: u64, row: Partial) -> Result<()> {
        let step = stamp / self.period_ns;
        if let Some(last) = self.last_row {
            let skipped = (stamp - last) / self.period_ns - 1;
            if skipped > 0 {
                for i in 0..6 {
                    if self.expected[i] {
                        self.note_missing(i, last / self.period_ns + 1, skipped);
                    }
                }
            }
        }
        self.last_row = Some(stamp);
        self.first_row.get_or_insert(stamp);
        self.rows += 1;
        for i in 0..6 {
            if self.expected[i] && row.values[i].is_none() {
                self.note_missing(i, step, 1);
            }
        }
        let nan6 = [f64::NAN; 6];
        let (x, v) = match row.values[Signal::State.index()] {
            Some(Value::State(x, v)) => (x, v),
            _ => (nan6, nan6),
        };
        let scalar = |s: Signal, absent: f64| match row.values[s.index()] {
            Some(Value::Scalar(a)) => a,
            _ => absent,
        };
        let mut a = nan6;
        a[COACH] = scalar(Signal::Coach, f64::NAN);
        a[BOGIE] = scalar(Signal::Bogie, f64::NAN);
        let rails = match row.values[Signal::Rails.index()] {
            Some(Value::Rails(h)) => h,
            _ => [f64::NAN; 4],
        };
        // No command topic at all: no controller, so no command (as `wagon simulate` writes it).
        let command_absent = if self.expected[Signal::Command.index()] {
            f64::NAN
        } else {
            0.0
        };
        let time = wagon_plant::seconds(stamp);
        if let Some(csv) = self.csv.as_mut() {
            csv.write_row(&TraceRow {
                step,
                time,
                displacement: &x,
                velocity: &v,
                acceleration: &a,
                rail_heights: &rails,
                force_command: scalar(Signal::Command, command_absent),
                applied_force: scalar(Signal::Force, f64::NAN),
            })?;
        }
        self.series.time.push(time);
        for (body, series) in [
            (COACH, &mut self.series.coach),
            (BOGIE, &mut self.series.bogie),
        ] {
            series.displacement.push(x[body]);
            series.velocity.push(v[body]);
            series.acceleration.push(a[body]);
        }
        Ok(())
    }

    /// Emits what is left and gives the run.
    pub fn finish(mut self) -> Result<RunData> {
        while let Some((stamp, row)) = self.pending.pop_first() {
            self.emit(stamp, row)?;
        }
        let csv = match self.csv.take() {
            Some(c) => {
                let path = c.path().to_owned();
                c.finish()?;
                Some(path)
            }
            None => None,
        };
        Ok(RunData {
            info: self.info,
            source: self.source,
            period_ns: self.period_ns,
            first_step: self.first_row.map(|s| s / self.period_ns),
            last_step: self.last_row.map(|s| s / self.period_ns),
            rows: self.rows,
            series: self.series,
            signals: self.counts.to_vec(),
            refused: self.refused,
            refused_examples: self.refused_examples,
            duplicates: self.duplicates,
            late: self.late,
            csv,
        })
    }
}

/// A run as read from a bag (or live): its rows' coach and bogie series, and what was missing.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    pub info: RunInfo,
    /// The bag (or what the input was).
    pub source: PathBuf,
    pub period_ns: u64,
    /// Steps of the first and the last row.
    pub first_step: Option<u64>,
    pub last_step: Option<u64>,
    /// Rows (steps with at least one message).
    pub rows: u64,
    /// Time and the coach and bogie series, one value per row (NaN where missing).
    pub series: RunSeries,
    /// Per signal: messages, missing steps.
    pub signals: Vec<SignalCount>,
    /// Messages refused (undecodable, malformed, off the step grid), with a few reasons.
    pub refused: u64,
    pub refused_examples: Vec<String>,
    /// Second messages of a signal for the same step (the first is used).
    pub duplicates: u64,
    /// Messages for a step already completed (arrived after every topic had gone past it).
    pub late: u64,
    /// The CSV written, if any.
    pub csv: Option<PathBuf>,
}

impl RunData {
    /// Sampling rate, Hz (`1 / period`, as `wagon simulate` computes it).
    pub fn sample_rate(&self) -> f64 {
        1.0 / wagon_plant::seconds(self.period_ns)
    }

    /// The count of `signal`.
    pub fn signal(&self, signal: Signal) -> &SignalCount {
        &self.signals[signal.index()]
    }

    /// An error unless every step from the first row to the last has a message of each of
    /// `signals` (those the run has).
    pub fn check_complete(&self, signals: &[Signal]) -> Result<()> {
        let gaps: Vec<String> = signals
            .iter()
            .map(|&s| self.signal(s))
            .filter(|c| c.expected && c.missing > 0)
            .map(|c| {
                let step = c.first_missing.unwrap_or(0);
                format!(
                    "{} has no message for {} step(s), the first step {step} (t = {} s)",
                    c.signal.topic().name,
                    c.missing,
                    wagon_plant::seconds(step * self.period_ns)
                )
            })
            .collect();
        if gaps.is_empty() {
            return Ok(());
        }
        let mut detail = gaps.join("; ");
        if self.refused > 0 {
            detail.push_str(&format!(
                "; {} message(s) refused, e.g. {}",
                self.refused,
                self.refused_examples.join(" | ")
            ));
        }
        Err(AnalyzeError::Invalid {
            path: self.source.clone(),
            detail,
        })
    }

    /// The figures of the coach and the bogie ([`RunFigures`]), settling measured from sim time
    /// `settle_after` within ±`band` m. Needs every step of the state and both accelerometers.
    pub fn figures(&self, settle_after: f64, band: f64) -> Result<RunFigures> {
        let needed: Vec<Signal> = Signal::ALL
            .into_iter()
            .filter(|s| s.needed_for_figures())
            .collect();
        self.check_complete(&needed)?;
        let t0 = self.series.time.first().copied().unwrap_or(0.0);
        let rate = self.sample_rate();
        let bodies: Vec<BodySignals<'_>> = REPORTED_BODIES
            .iter()
            .map(|&name| {
                let b = if name == BODY_NAMES[COACH] {
                    &self.series.coach
                } else {
                    &self.series.bogie
                };
                BodySignals {
                    name,
                    displacement: &b.displacement,
                    velocity: &b.velocity,
                    acceleration: &b.acceleration,
                    sample_rate: rate,
                }
            })
            .collect();
        // The series start at the first row; settling is measured from `settle_after` sim time.
        let settle_after = if t0 > 0.0 {
            (settle_after - t0).max(0.0)
        } else {
            settle_after
        };
        RunFigures::new(
            self.info.run.clone(),
            self.info.coupling_label(),
            &bodies,
            settle_after,
            band,
        )
        .map_err(|source| AnalyzeError::Figures {
            path: self.source.clone(),
            run: self.info.run.clone(),
            source,
        })
    }

    /// The running comfort figures of the coach and the bogie over the last `window_s` seconds of
    /// the run (the Wk filter run from the first row): what `/ride/comfort` says at the last step.
    pub fn running_comfort(&self, window_s: f64) -> Result<Vec<(&'static str, WindowComfort)>> {
        REPORTED_BODIES
            .iter()
            .map(|&name| {
                let body = if name == BODY_NAMES[COACH] {
                    &self.series.coach
                } else {
                    &self.series.bogie
                };
                RunningComfort::of_series(&body.acceleration, self.sample_rate(), window_s)
                    .map(|f| (name, f))
                    .map_err(|source| AnalyzeError::Figures {
                        path: self.source.clone(),
                        run: self.info.run.clone(),
                        source,
                    })
            })
            .collect()
    }

    /// Notes on what the input lacked that do not stop the figures (refused, duplicate or late
    /// messages; steps missing on the other topics).
    pub fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        for c in &self.signals {
            if c.expected && c.missing > 0 && !c.signal.needed_for_figures() {
                out.push(format!(
                    "{} has no message for {} step(s) (NaN in the CSV), the first step {}",
                    c.signal.topic().name,
                    c.missing,
                    c.first_missing.unwrap_or(0)
                ));
            }
            if !c.expected && c.signal != Signal::Command {
                out.push(format!(
                    "no {} in the bag (NaN in the CSV)",
                    c.signal.topic().name
                ));
            }
        }
        if self.refused > 0 {
            out.push(format!(
                "{} message(s) refused, e.g. {}",
                self.refused,
                self.refused_examples.join(" | ")
            ));
        }
        if self.duplicates > 0 {
            out.push(format!(
                "{} duplicate message(s) for a step already received (the first is used)",
                self.duplicates
            ));
        }
        if self.late > 0 {
            out.push(format!(
                "{} message(s) arrived after their step was complete (not used)",
                self.late
            ));
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// Bags
// ---------------------------------------------------------------------------------------------

/// `pkg/Type` (older bags) as `pkg/msg/Type`.
fn full_type_name(t: &str) -> String {
    let parts: Vec<&str> = t.split('/').collect();
    match parts.as_slice() {
        [pkg, name] => format!("{pkg}/msg/{name}"),
        _ => t.to_owned(),
    }
}

/// A bag opened as a wagon run.
pub struct BagRun {
    path: PathBuf,
    bag: Bag,
    /// What the bag's metadata says about the run.
    pub info: RunInfo,
    /// Control period, ns (metadata, else the spacing of the first `/wagon/state` stamps).
    pub period_ns: u64,
    /// The wagon signals the bag has messages of.
    pub signals: Vec<Signal>,
}

impl std::fmt::Debug for BagRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagRun")
            .field("path", &self.path)
            .field("info", &self.info)
            .field("period_ns", &self.period_ns)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

impl BagRun {
    /// Opens `path` and checks that it holds a wagon run: `/wagon/state` and both accelerometers
    /// with messages of their types (the error lists what is missing and what the bag has).
    pub fn open(path: impl AsRef<Path>) -> Result<BagRun> {
        let path = path.as_ref().to_path_buf();
        let bag = Bag::open(&path)?;
        let mut missing = Vec::new();
        let mut missing_other = Vec::new();
        let mut wrong = Vec::new();
        let mut signals = Vec::new();
        for s in Signal::ALL {
            let t = s.topic();
            match bag.topic(t.name) {
                Some(have) if full_type_name(&have.type_name) != t.type_name => {
                    wrong.push(format!(
                        "{} has type {}, not {}",
                        t.name, have.type_name, t.type_name
                    ))
                }
                Some(have) if have.serialization_format != "cdr" => wrong.push(format!(
                    "{} is serialized as `{}`, not cdr",
                    t.name, have.serialization_format
                )),
                Some(have) if have.message_count > 0 => signals.push(s),
                _ if s.needed_for_figures() => missing.push(t),
                _ => missing_other.push(t),
            }
        }
        if !wrong.is_empty() || !missing.is_empty() {
            let list = |v: &[TopicInfo]| {
                v.iter()
                    .map(|t| format!("{} ({})", t.name, t.type_name))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut parts = Vec::new();
            if !missing.is_empty() {
                parts.push(format!(
                    "no messages of {}, which the figures need",
                    list(&missing)
                ));
            }
            parts.extend(wrong);
            if !missing_other.is_empty() {
                parts.push(format!("also absent: {}", list(&missing_other)));
            }
            let has: Vec<String> = bag
                .topics()
                .iter()
                .map(|t| {
                    format!(
                        "{} ({}, {} message(s))",
                        t.name, t.type_name, t.message_count
                    )
                })
                .collect();
            let has = if has.is_empty() {
                "no topics".to_owned()
            } else {
                format!("topics {}", has.join(", "))
            };
            return Err(AnalyzeError::NotAWagonRun {
                detail: format!("{}; the bag has {has}", parts.join("; ")),
                missing: missing.iter().map(|t| t.name).collect(),
                path,
            });
        }
        let fallback = path
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "bag".to_owned());
        // `runs/x/pid/bag` is `pid`'s bag: name it after the parent when the directory is `bag`.
        let fallback = if fallback == "bag" {
            path.canonicalize()
                .ok()
                .and_then(|p| {
                    p.parent()
                        .and_then(|q| q.file_name())
                        .map(|n| n.to_string_lossy().into_owned())
                })
                .unwrap_or(fallback)
        } else {
            fallback
        };
        let invalid = |detail: String| AnalyzeError::Invalid {
            path: path.clone(),
            detail,
        };
        let info = match bag.metadata() {
            Some(m) => RunInfo::from_custom_data(&m.custom_data, &fallback).map_err(invalid)?,
            None => RunInfo::named(fallback),
        };
        let period_ns = match info.control_period {
            Some(p) => period_ns_of(p).map_err(|e| invalid(format!("metadata.yaml: {e}")))?,
            None => infer_period(&bag).map_err(invalid)?,
        };
        Ok(BagRun {
            path,
            bag,
            info,
            period_ns,
            signals,
        })
    }

    /// The bag.
    pub fn bag(&self) -> &Bag {
        &self.bag
    }

    /// The bag's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads every message of the wagon topics into a [`RunData`], writing the rows to `csv`
    /// (a file) if given.
    pub fn read(&self, csv: Option<&Path>) -> Result<RunData> {
        let csv = csv.map(|p| TraceCsv::create(p, &BODY_NAMES)).transpose()?;
        let full = csv.is_some();
        let mut a = Assembler::new(
            self.info.clone(),
            &self.path,
            self.period_ns,
            &self.signals,
            csv,
        );
        let topics: BTreeSet<String> = self
            .signals
            .iter()
            .map(|s| s.topic().name.to_owned())
            .collect();
        // Decoding runs on the reader threads, the rows on this one.
        let bag = &self.bag;
        self.bag
            .messages_with(ReadOptions {
                topics: Some(topics),
                ..ReadOptions::default()
            })
            .for_each_mapped(
                |topic, data| {
                    let name = &bag.topics()[topic].name;
                    if full {
                        Decoded::new(name, data)
                    } else {
                        Decoded::for_figures(name, data)
                    }
                },
                |_, decoded| a.push_decoded(decoded),
            )?;
        a.finish()
    }
}

/// The control period of a bag without metadata: the spacing of its first two `/wagon/state`
/// stamps.
fn infer_period(bag: &Bag) -> std::result::Result<u64, String> {
    let mut stamps = Vec::new();
    for m in bag.messages_with(ReadOptions {
        topics: Some(BTreeSet::from([topics::WAGON_STATE.name.to_owned()])),
        ..ReadOptions::default()
    }) {
        let m = m.map_err(|e| e.to_string())?;
        if let Ok((stamp, _)) = decode(Signal::State, &m.data) {
            if stamps.last().is_none_or(|&l| l != stamp) {
                stamps.push(stamp);
            }
        }
        if stamps.len() == 2 {
            break;
        }
    }
    match stamps.as_slice() {
        [a, b] if b > a => Ok(b - a),
        _ => Err(format!(
            "cannot tell the control period: the metadata has no `{}` and {} has fewer than two \
             increasing stamps",
            keys::CONTROL_PERIOD,
            topics::WAGON_STATE.name
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// The command
// ---------------------------------------------------------------------------------------------

/// A bag read for the command, with the settling it was analysed with.
#[derive(Debug, Clone)]
pub struct AnalyzedRun {
    pub data: RunData,
    pub settle_after: f64,
    pub band: f64,
    pub figures: RunFigures,
    /// Window of `running_comfort`, s.
    pub comfort_window: f64,
    /// Per reported body, the comfort figures of the last window.
    pub running_comfort: Vec<(&'static str, WindowComfort)>,
}

/// The JSON `analyze --json` prints: `bags` (what each bag held), `runs` (name, coupling, bodies
/// with their figures) and `improvement_percent` (of the last run over the first, or null), the
/// last two as `wagon simulate --json` has them.
pub fn json_report(runs: &[AnalyzedRun], figures_written: &[PathBuf]) -> Result<serde_json::Value> {
    let bags = runs
        .iter()
        .map(|r| -> Result<serde_json::Value> {
            let d = &r.data;
            let signals: serde_json::Map<_, _> = d
                .signals
                .iter()
                .filter(|c| c.expected)
                .map(|c| {
                    (
                        c.signal.topic().name.to_owned(),
                        json!({"messages": c.messages, "missing_steps": c.missing}),
                    )
                })
                .collect();
            Ok(json!({
                "path": d.source.display().to_string(),
                "scenario": d.info.scenario,
                "run": d.info.run,
                "coupling": d.info.coupling,
                "control_period": wagon_plant::seconds(d.period_ns),
                "first_step": d.first_step,
                "last_step": d.last_step,
                "steps": d.rows,
                "settle_after": r.settle_after,
                "settling_band": r.band,
                "topics": signals,
                "refused": d.refused,
                "duplicates": d.duplicates,
                "late": d.late,
                "csv": d.csv.as_ref().map(|p| p.display().to_string()),
                "running_comfort": {
                    "window_s": r.comfort_window,
                    "at": d.series.time.last(),
                    "bodies": r.running_comfort.iter().map(|(n, f)| Ok((n.to_string(), serde_json::to_value(f)?))).collect::<std::result::Result<serde_json::Map<_, _>, serde_json::Error>>()?,
                },
            }))
        })
        .collect::<Result<Vec<_>>>()?;
    let figures: Vec<RunFigures> = runs.iter().map(|r| r.figures.clone()).collect();
    let runs_json = figures
        .iter()
        .map(|f| {
            let bodies: serde_json::Map<_, _> = f
                .bodies
                .iter()
                .map(|(n, b)| Ok((n.clone(), serde_json::to_value(b)?)))
                .collect::<std::result::Result<_, serde_json::Error>>()?;
            Ok(json!({"name": f.run, "coupling": f.coupling, "bodies": bodies}))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "bags": bags,
        "runs": runs_json,
        "improvement_percent": serde_json::to_value(improvements(&figures))?,
        "figures": figures_written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
    }))
}

/// Reads the bag(s) of `args`, writes CSVs and figures if asked, and returns what was analysed.
pub fn analyze_bags(args: &AnalyzeArgs) -> Result<(Vec<AnalyzedRun>, Vec<PathBuf>)> {
    if !(args.comfort_window.is_finite() && args.comfort_window > 0.0) {
        return Err(AnalyzeError::Usage(format!(
            "--comfort-window {}: must be a finite number of seconds > 0",
            args.comfort_window
        )));
    }
    for (what, v) in [("--settle-after", args.settle_after), ("--band", args.band)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) || (what == "--band" && v == 0.0) {
                return Err(AnalyzeError::Usage(format!(
                    "{what} {v}: must be a finite number {}",
                    if what == "--band" { "> 0" } else { ">= 0" }
                )));
            }
        }
    }
    let paths: Vec<&Path> = std::iter::once(args.bag.as_path())
        .chain(args.compare.as_deref())
        .collect();
    let opened = paths.iter().map(BagRun::open).collect::<Result<Vec<_>>>()?;
    if let Some(dir) = &args.csv {
        std::fs::create_dir_all(dir).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot create CSV directory {}: {e}", dir.display()),
            )
        })?;
    }
    let mut used_names = BTreeSet::new();
    let mut runs = Vec::new();
    for b in &opened {
        let csv = args.csv.as_ref().map(|dir| {
            let mut name = b.info.run.clone();
            let mut n = 2;
            while !used_names.insert(name.clone()) {
                name = format!("{}-{n}", b.info.run);
                n += 1;
            }
            dir.join(format!("{name}.csv"))
        });
        let data = b.read(csv.as_deref())?;
        let settle_after = args.settle_after.or(data.info.settle_after).unwrap_or(0.0);
        let band = args
            .band
            .or(data.info.settling_band)
            .unwrap_or(DEFAULT_SETTLING_BAND);
        let figures = data.figures(settle_after, band)?;
        let running_comfort = data.running_comfort(args.comfort_window)?;
        runs.push(AnalyzedRun {
            data,
            settle_after,
            band,
            figures,
            comfort_window: args.comfort_window,
            running_comfort,
        });
    }
    let written = match &args.plot {
        Some(dir) => {
            let series: Vec<RunSeries> = runs.iter().map(|r| r.data.series.clone()).collect();
            wagon_plot::paper_figures(dir, &series)?
        }
        None => Vec::new(),
    };
    Ok((runs, written))
}

/// Writes the report of `args` (table or JSON) to `out`; notes on what the bags lacked go to
/// stderr.
pub fn analyze_to(args: &AnalyzeArgs, out: &mut dyn Write) -> Result<()> {
    let (runs, written) = analyze_bags(args)?;
    for r in &runs {
        for n in r.data.notes() {
            eprintln!("wagon_bag analyze: {}: {n}", r.data.source.display());
        }
    }
    if args.json {
        let v = json_report(&runs, &written)?;
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    for r in &runs {
        let d = &r.data;
        let what = match (&d.info.scenario, &d.info.coupling) {
            (Some(s), Some(c)) => format!("run `{}` of scenario {s}, coupling {c}", d.info.run),
            (Some(s), None) => format!("run `{}` of scenario {s}", d.info.run),
            (None, Some(c)) => format!("run `{}`, coupling {c}", d.info.run),
            (None, None) => format!("run `{}`", d.info.run),
        };
        let (t0, t1) = match (d.series.time.first(), d.series.time.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => (0.0, 0.0),
        };
        writeln!(out, "Bag {}: {what}", d.source.display())?;
        writeln!(
            out,
            "  {} steps of {} s, t = {t0} s to {t1} s; settling after t = {} s within ±{} m",
            d.rows,
            wagon_plant::seconds(d.period_ns),
            r.settle_after,
            r.band
        )?;
        for (body, f) in &r.running_comfort {
            writeln!(
                out,
                "  {body}, last {} s (as /ride/comfort): Wk RMS {:.4} m/s² ({}), Sperling Wz {}, peak {:.4} m/s², RMS {:.4} m/s²",
                f.window_s,
                f.weighted_rms_wk,
                f.label,
                f.sperling_wz.map_or("-".into(), |w| format!("{w:.3}")),
                f.peak,
                f.rms
            )?;
        }
    }
    writeln!(out)?;
    let figures: Vec<RunFigures> = runs.iter().map(|r| r.figures.clone()).collect();
    write!(out, "{}", table(&figures))?;
    let csvs: Vec<&PathBuf> = runs.iter().filter_map(|r| r.data.csv.as_ref()).collect();
    if !csvs.is_empty() {
        writeln!(out, "\nSamples written:")?;
        for p in csvs {
            writeln!(out, "  {}", p.display())?;
        }
    }
    if !written.is_empty() {
        writeln!(out, "\nFigures written:")?;
        for p in &written {
            writeln!(out, "  {}", p.display())?;
        }
    }
    Ok(())
}

/// `wagon_bag analyze`: prints the report of `args` on stdout.
pub fn run(args: &AnalyzeArgs) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    analyze_to(args, &mut lock)?;
    lock.flush()?;
    Ok(())
}
