//! ROS 2 logging for the node executables: a [`log::Log`] that writes rcl's console lines and
//! publishes the node's own lines on `/rosout` as `rcl_interfaces/msg/Log`.
//!
//! * **Console** (stderr, or stdout with `RCUTILS_LOGGING_USE_STDOUT=1`, as rcutils): one line a
//!   record in `RCUTILS_CONSOLE_OUTPUT_FORMAT`, default rcutils' `[{severity}] [{time}] [{name}]:
//!   {message}`, e.g. `[INFO] [1797434083.123456789] [wagon_plant]: lockstep stepping, ...`. Tokens:
//!   `{severity}`, `{name}`, `{message}`, `{time}` (system time, `sec.nanosec`),
//!   `{time_as_nanoseconds}`, `{function_name}` (the Rust module path: the `log` crate knows no
//!   function), `{file_name}`, `{line_number}`; any other text is copied as it is. No colours.
//! * **Names**: the node's own lines (of a crate of this workspace, [`is_node_code`]) carry the
//!   node's logger name (rcl's: the fully qualified name without the leading `/`, `.` for `/`,
//!   e.g. `wagon_plant` or `sim.plant2`); the DDS stack's and other libraries' lines carry their
//!   `log` target, e.g. `rustdds::network::udp_sender`, and go to the console only, as rcl's
//!   external-library logs do.
//! * **Severity** ([`LogFilter`]): `--ros-args --log-level LEVEL` (every logger) and
//!   `--log-level NAME:=LEVEL` (NAME the node's logger name, or a target prefix such as `rustdds`
//!   or `rustdds.discovery`); the last rule for a name wins. Without a rule, `RUST_LOG` (set and
//!   not empty, `env_logger` syntax) decides; without that, the node's lines from info and the
//!   libraries' from warn (RustDDS logs every discovery event at info). A global `--log-level`
//!   above warn raises the libraries too. `fatal` shows nothing: no Rust code logs at fatal.
//! * **`/rosout`**: each of the node's own lines that passes the filter is also published once
//!   [`attach`] has given the logger the node's `/rosout` publisher (lines before it reach the
//!   console only). The publisher never waits ([`crate::qos::rosout_qos`]): a full writer loses
//!   the `/rosout` copy, never the console line. The logger never panics and never blocks on
//!   anything but the console stream.
//!   `--disable-rosout-logs` / `--disable-stdout-logs` turn either side off, as in rcl.

use std::borrow::Cow;
use std::cell::Cell;
use std::fmt::Write as _;
use std::io::Write as _;
use std::sync::{Arc, OnceLock, RwLock, Weak};
use std::time::{SystemTime, UNIX_EPOCH};

use log::{Level, LevelFilter, Metadata, Record};
use ros2_client::builtin_interfaces::Time;
use ros2_client::log::Log;
use ros2_client::Publisher;

use crate::ros_args::{LogLevelRule, RosArgs};

/// The variable rcutils reads the console format from, and its default.
pub const FORMAT_VAR: &str = "RCUTILS_CONSOLE_OUTPUT_FORMAT";
pub const DEFAULT_FORMAT: &str = "[{severity}] [{time}] [{name}]: {message}";
/// The libraries' least severity without a rule or `RUST_LOG`.
pub const LIBRARY_LEVEL: Severity = Severity::Warn;
/// The node's least severity without a rule or `RUST_LOG` (rcl's default).
pub const NODE_LEVEL: Severity = Severity::Info;

/// The crates whose lines are the node's own: this workspace's (every `wagon_*` crate, the
/// controller, the track and the comfort indices).
const NODE_CRATE_PREFIXES: [&str; 4] = ["wagon_", "pid_controller", "track_input", "ride_comfort"];

/// Library warnings that report no fault in these nodes, logged at debug instead: ros2-client
/// warns whenever `ROS_DISTRO` is unset, which is the normal case for a node started outside a
/// sourced ROS installation (`wagon run`, the tests); a set but other `ROS_DISTRO` still warns.
/// Each entry: the `log` target and the start of the message.
const BENIGN_WARNINGS: [(&str, &str); 1] =
    [("ros2_client::distributions", "ROS_DISTRO is not set")];

/// The level a record is shown at: its own, or debug for a [`BENIGN_WARNINGS`] line.
fn shown_level(target: &str, level: Level, message: &str) -> Level {
    let benign = level == Level::Warn
        && BENIGN_WARNINGS
            .iter()
            .any(|(t, start)| *t == target && message.starts_with(start));
    if benign {
        Level::Debug
    } else {
        level
    }
}

/// An rcl severity, with its number in `rcl_interfaces/msg/Log`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Debug = 10,
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl Severity {
    /// The names `--log-level` takes, as rcl (any case).
    pub const NAMES: [&'static str; 5] = ["debug", "info", "warn", "error", "fatal"];

    /// Parses a severity name, case-insensitively (`Info`, `WARN`, ...).
    pub fn parse(s: &str) -> Option<Severity> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Some(Severity::Debug),
            "info" => Some(Severity::Info),
            "warn" => Some(Severity::Warn),
            "error" => Some(Severity::Error),
            "fatal" => Some(Severity::Fatal),
            _ => None,
        }
    }

    /// The severity of a `log` record (trace is below rcl's debug; it is shown as debug).
    pub fn of(level: Level) -> Severity {
        match level {
            Level::Error => Severity::Error,
            Level::Warn => Severity::Warn,
            Level::Info => Severity::Info,
            Level::Debug | Level::Trace => Severity::Debug,
        }
    }

    /// The console label, as rcutils prints it.
    pub fn label(self) -> &'static str {
        match self {
            Severity::Debug => "DEBUG",
            Severity::Info => "INFO",
            Severity::Warn => "WARN",
            Severity::Error => "ERROR",
            Severity::Fatal => "FATAL",
        }
    }

    /// The `log` records this severity lets through.
    pub fn level_filter(self) -> LevelFilter {
        match self {
            Severity::Debug => LevelFilter::Debug,
            Severity::Info => LevelFilter::Info,
            Severity::Warn => LevelFilter::Warn,
            Severity::Error => LevelFilter::Error,
            Severity::Fatal => LevelFilter::Off,
        }
    }
}

/// rcl's logger name of node `name` in `namespace`: `/sim` + `plant2` gives `sim.plant2`.
pub fn logger_name(namespace: &str, name: &str) -> String {
    let ns = namespace.trim_matches('/');
    if ns.is_empty() {
        name.to_string()
    } else {
        format!("{}.{name}", ns.replace('/', "."))
    }
}

/// Whether a record of `target` comes from this workspace's code, i.e. is the node's own line.
pub fn is_node_code(target: &str) -> bool {
    let krate = target.split("::").next().unwrap_or(target);
    NODE_CRATE_PREFIXES.iter().any(|p| krate.starts_with(p))
}

/// Which records are shown, from `--log-level` rules and `RUST_LOG`.
pub struct LogFilter {
    node_name: String,
    rules: Vec<LogLevelRule>,
    rust_log: Option<env_filter::Filter>,
}

impl LogFilter {
    /// The filter of node `node_name` (its logger name) with the command line's `rules` and
    /// `rust_log` (the value of `RUST_LOG`; `None` or empty: not set).
    pub fn new(node_name: &str, rules: &[LogLevelRule], rust_log: Option<&str>) -> LogFilter {
        let rust_log = rust_log.filter(|s| !s.trim().is_empty()).map(|s| {
            let mut b = env_filter::Builder::new();
            b.parse(s);
            b.build()
        });
        LogFilter {
            node_name: node_name.to_string(),
            rules: rules.to_vec(),
            rust_log,
        }
    }

    /// The last rule for every logger (`--log-level LEVEL`).
    fn global(&self) -> Option<Severity> {
        self.rules
            .iter()
            .rev()
            .find(|r| r.logger.is_none())
            .map(|r| r.severity)
    }

    /// The last rule naming the node, or the longest target prefix of a library's line.
    fn named(&self, target: &str, own: bool) -> Option<Severity> {
        let mut best: Option<(usize, Severity)> = None;
        for r in &self.rules {
            let Some(logger) = &r.logger else { continue };
            let len = if own {
                (*logger == self.node_name).then_some(usize::MAX)
            } else {
                let prefix = logger.replace('.', "::");
                let under = target == prefix
                    || target
                        .strip_prefix(prefix.as_str())
                        .is_some_and(|rest| rest.starts_with("::"));
                under.then_some(prefix.len())
            };
            if let Some(len) = len {
                if best.is_none_or(|(l, _)| len >= l) {
                    best = Some((len, r.severity));
                }
            }
        }
        best.map(|(_, s)| s)
    }

    /// Whether a record of `level` from `target` is shown.
    pub fn enabled(&self, metadata: &Metadata) -> bool {
        let target = metadata.target();
        let own = is_node_code(target);
        let rule = self
            .named(target, own)
            .or_else(|| if own { self.global() } else { None });
        if let Some(severity) = rule {
            return metadata.level() <= severity.level_filter();
        }
        if let Some(f) = &self.rust_log {
            return f.enabled(metadata);
        }
        let least = if own {
            NODE_LEVEL
        } else {
            self.global()
                .map_or(LIBRARY_LEVEL, |g| g.max(LIBRARY_LEVEL))
        };
        metadata.level() <= least.level_filter()
    }

    /// The most verbose level any record may pass ([`log::set_max_level`]).
    pub fn max_level(&self) -> LevelFilter {
        let rules = self.rules.iter().map(|r| r.severity.level_filter());
        let rust_log = self.rust_log.iter().map(|f| f.filter());
        rules
            .chain(rust_log)
            .chain([NODE_LEVEL.level_filter()])
            .max()
            .unwrap_or(LevelFilter::Info)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Piece {
    Text(String),
    Severity,
    Name,
    Message,
    Time,
    TimeNanoseconds,
    Function,
    File,
    Line,
}

/// A parsed `RCUTILS_CONSOLE_OUTPUT_FORMAT`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConsoleFormat(Vec<Piece>);

/// What a console line is made of.
pub struct Line<'a> {
    pub severity: Severity,
    pub name: &'a str,
    pub message: &'a str,
    /// System time of the record, ns since 1970.
    pub time_ns: i64,
    pub function: &'a str,
    pub file: &'a str,
    pub line: u32,
}

impl ConsoleFormat {
    /// Parses a format; text that is not one of the tokens is kept as it is.
    pub fn parse(format: &str) -> ConsoleFormat {
        let mut pieces = Vec::new();
        let mut text = String::new();
        let mut rest = format;
        while let Some(open) = rest.find('{') {
            text.push_str(&rest[..open]);
            let after = &rest[open..];
            let token = after.find('}').map(|close| (&after[1..close], close));
            let piece = token.and_then(|(name, _)| match name {
                "severity" => Some(Piece::Severity),
                "name" => Some(Piece::Name),
                "message" => Some(Piece::Message),
                "time" => Some(Piece::Time),
                "time_as_nanoseconds" => Some(Piece::TimeNanoseconds),
                "function_name" => Some(Piece::Function),
                "file_name" => Some(Piece::File),
                "line_number" => Some(Piece::Line),
                _ => None,
            });
            match (piece, token) {
                (Some(p), Some((_, close))) => {
                    if !text.is_empty() {
                        pieces.push(Piece::Text(std::mem::take(&mut text)));
                    }
                    pieces.push(p);
                    rest = &after[close + 1..];
                }
                _ => {
                    text.push('{');
                    rest = &after[1..];
                }
            }
        }
        text.push_str(rest);
        if !text.is_empty() {
            pieces.push(Piece::Text(text));
        }
        ConsoleFormat(pieces)
    }

    /// The format rcutils would use in this environment.
    pub fn from_env() -> ConsoleFormat {
        let var = std::env::var(FORMAT_VAR).ok().filter(|s| !s.is_empty());
        ConsoleFormat::parse(var.as_deref().unwrap_or(DEFAULT_FORMAT))
    }

    /// One console line, without its newline.
    pub fn render(&self, l: &Line) -> String {
        let mut out = String::with_capacity(64 + l.message.len());
        for p in &self.0 {
            // Writing to a String cannot fail.
            let _ = match p {
                Piece::Text(t) => out.write_str(t),
                Piece::Severity => out.write_str(l.severity.label()),
                Piece::Name => out.write_str(l.name),
                Piece::Message => out.write_str(l.message),
                Piece::Time => write!(
                    out,
                    "{}.{:09}",
                    l.time_ns.div_euclid(1_000_000_000),
                    l.time_ns.rem_euclid(1_000_000_000)
                ),
                Piece::TimeNanoseconds => write!(out, "{}", l.time_ns),
                Piece::Function => out.write_str(l.function),
                Piece::File => out.write_str(l.file),
                Piece::Line => write!(out, "{}", l.line),
            };
        }
        out
    }
}

/// The process's logger ([`install`]).
pub struct RosLogger {
    filter: LogFilter,
    format: ConsoleFormat,
    console: bool,
    use_stdout: bool,
    rosout_logs: bool,
    /// The node's logger name and `/rosout` publisher, once [`attach`]ed; the node owns the
    /// publisher, so a dropped node stops the forwarding.
    node: RwLock<(String, Weak<Publisher<Log>>)>,
}

static LOGGER: OnceLock<RosLogger> = OnceLock::new();

thread_local! {
    /// Set while this thread publishes a record on `/rosout`, so that whatever RustDDS logs
    /// meanwhile is not published in turn.
    static PUBLISHING: Cell<bool> = const { Cell::new(false) };
}

impl RosLogger {
    /// The logger of node `default_name` as `args` renames it, in this environment.
    pub fn new(args: &RosArgs, default_name: &str) -> RosLogger {
        let name = logger_name(
            &args.namespace(default_name, "/"),
            &args.node_name(default_name),
        );
        let rust_log = std::env::var("RUST_LOG").ok();
        RosLogger {
            filter: LogFilter::new(&name, &args.log_levels, rust_log.as_deref()),
            format: ConsoleFormat::from_env(),
            console: args.stdout_logs,
            use_stdout: std::env::var("RCUTILS_LOGGING_USE_STDOUT").is_ok_and(|v| v == "1"),
            rosout_logs: args.rosout_logs,
            node: RwLock::new((name, Weak::new())),
        }
    }
}

impl log::Log for RosLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        self.filter.enabled(metadata)
    }

    fn log(&self, record: &Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let time_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
        let own = is_node_code(record.target());
        let (name, rosout) = match self.node.read() {
            Ok(n) => (
                Cow::Owned(n.0.clone()),
                own.then(|| n.1.upgrade()).flatten(),
            ),
            Err(_) => (Cow::Borrowed("?"), None),
        };
        let message = record.args().to_string();
        let level = shown_level(record.target(), record.level(), &message);
        if level != record.level()
            && !self.enabled(
                &Metadata::builder()
                    .level(level)
                    .target(record.target())
                    .build(),
            )
        {
            return;
        }
        let severity = Severity::of(level);
        let line = Line {
            severity,
            name: if own { &name } else { record.target() },
            message: &message,
            time_ns,
            function: record.module_path().unwrap_or(""),
            file: record.file().unwrap_or(""),
            line: record.line().unwrap_or(0),
        };
        if self.console {
            let mut text = self.format.render(&line);
            text.push('\n');
            // A closed console is no reason to stop the node.
            let _ = if self.use_stdout {
                std::io::stdout().lock().write_all(text.as_bytes())
            } else {
                std::io::stderr().lock().write_all(text.as_bytes())
            };
        }
        let Some(rosout) = rosout.filter(|_| self.rosout_logs) else {
            return;
        };
        if PUBLISHING.with(|p| p.replace(true)) {
            return;
        }
        let log = Log {
            stamp: Time::from_nanos(time_ns),
            level: severity as u8,
            name: name.to_string(),
            msg: message.clone(),
            file: line.file.to_string(),
            function: line.function.to_string(),
            line: line.line,
        };
        // WouldBlock (a full writer; RustDDS logs it) or a closed participant: the console
        // has the line.
        let _ = rosout.publish(log);
        PUBLISHING.with(|p| p.set(false));
    }

    fn flush(&self) {
        let _ = std::io::stderr().flush();
        let _ = std::io::stdout().flush();
    }
}

/// Installs the ROS logger for node `default_name`, from the process's command line and
/// environment. A command line that does not parse gets the defaults here: [`crate::node::start`]
/// reports its error. Does nothing if a logger is installed already.
pub fn install(default_name: &str) {
    let args = RosArgs::from_env().unwrap_or_default();
    let logger = LOGGER.get_or_init(|| RosLogger::new(&args, default_name));
    if log::set_logger(logger).is_ok() {
        log::set_max_level(logger.filter.max_level());
    }
}

/// Gives the installed logger the node's logger name and `/rosout` publisher: from now on the
/// node's lines are published there too, while the node keeps `rosout` alive. Without
/// [`install`] (a test, another executable) it does nothing.
pub fn attach(logger_name: &str, rosout: &Arc<Publisher<Log>>) {
    if let Some(logger) = LOGGER.get() {
        if let Ok(mut node) = logger.node.write() {
            *node = (logger_name.to_string(), Arc::downgrade(rosout));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(level: Level, target: &str) -> Metadata<'_> {
        Metadata::builder().level(level).target(target).build()
    }

    fn filter(cmd: &str, rust_log: Option<&str>) -> LogFilter {
        let args = RosArgs::parse(cmd.split_whitespace()).unwrap();
        LogFilter::new("wagon_plant", &args.log_levels, rust_log)
    }

    const NODE: &str = "wagon_plant_node::run";
    const DDS: &str = "rustdds::network::udp_sender";

    #[test]
    fn an_unset_ros_distro_is_debug_and_a_mismatch_still_warns() {
        let target = "ros2_client::distributions";
        let unset = "ROS_DISTRO is not set; ros2-client was built for 'kilted'.";
        let other = "ROS_DISTRO='humble' but ros2-client was built for 'kilted'.";
        assert_eq!(shown_level(target, Level::Warn, unset), Level::Debug);
        assert_eq!(shown_level(target, Level::Warn, other), Level::Warn);
        assert_eq!(shown_level(DDS, Level::Warn, unset), Level::Warn);
        let default = filter("", None);
        assert!(!default.enabled(&meta(Level::Debug, target)));
        assert!(default.enabled(&meta(Level::Warn, target)));
    }

    #[test]
    fn default_filter_is_info_for_the_node_and_warn_for_libraries() {
        let f = filter("p", None);
        assert!(f.enabled(&meta(Level::Info, NODE)));
        assert!(!f.enabled(&meta(Level::Debug, NODE)));
        assert!(!f.enabled(&meta(Level::Info, DDS)));
        assert!(f.enabled(&meta(Level::Warn, DDS)));
        assert!(f.enabled(&meta(Level::Info, "wagon_ros::node")));
        assert!(!f.enabled(&meta(Level::Info, "ros2_client::node")));
        assert_eq!(f.max_level(), LevelFilter::Info);
    }

    #[test]
    fn log_level_rules() {
        let f = filter("p --ros-args --log-level warn", None);
        assert!(!f.enabled(&meta(Level::Info, NODE)));
        assert!(f.enabled(&meta(Level::Warn, NODE)));
        assert!(f.enabled(&meta(Level::Warn, DDS)));
        let f = filter("p --ros-args --log-level DEBUG", None);
        assert!(f.enabled(&meta(Level::Debug, NODE)));
        assert!(!f.enabled(&meta(Level::Trace, NODE)));
        // A global debug does not open RustDDS's discovery chatter: it is named or RUST_LOG'd.
        assert!(!f.enabled(&meta(Level::Info, DDS)));
        let f = filter("p --ros-args --log-level error", None);
        assert!(!f.enabled(&meta(Level::Warn, DDS)));
        let f = filter(
            "p --ros-args --log-level wagon_plant:=Debug --log-level rustdds:=info \
             --log-level rustdds.network:=error",
            None,
        );
        assert!(f.enabled(&meta(Level::Debug, NODE)));
        assert!(f.enabled(&meta(Level::Info, "rustdds::discovery")));
        assert!(!f.enabled(&meta(Level::Warn, DDS)));
        assert!(!f.enabled(&meta(Level::Info, "rustdds_other")));
        assert_eq!(f.max_level(), LevelFilter::Debug);
        // Another node's rule is not this node's; the later of two rules wins.
        let f = filter(
            "p --ros-args --log-level pid_controller:=debug --log-level info --log-level fatal",
            None,
        );
        assert!(!f.enabled(&meta(Level::Debug, NODE)));
        assert!(!f.enabled(&meta(Level::Error, NODE)));
    }

    #[test]
    fn rust_log_decides_where_no_rule_does() {
        let f = filter("p", Some("warn,rustdds::discovery=debug"));
        assert!(!f.enabled(&meta(Level::Info, NODE)));
        assert!(f.enabled(&meta(Level::Debug, "rustdds::discovery::x")));
        assert!(!f.enabled(&meta(Level::Info, DDS)));
        assert_eq!(f.max_level(), LevelFilter::Debug);
        let f = filter("p --ros-args --log-level info", Some("warn"));
        assert!(f.enabled(&meta(Level::Info, NODE)));
        assert!(!f.enabled(&meta(Level::Info, DDS)));
        let f = filter("p", Some(" "));
        assert!(f.enabled(&meta(Level::Info, NODE)) && !f.enabled(&meta(Level::Info, DDS)));
    }

    fn line(message: &str) -> Line<'_> {
        Line {
            severity: Severity::Warn,
            name: "sim.plant2",
            message,
            time_ns: 1_797_434_083_000_000_042,
            function: "wagon_plant_node::run",
            file: "wagon_plant/node/src/run.rs",
            line: 108,
        }
    }

    #[test]
    fn console_format_as_rcutils() {
        let f = ConsoleFormat::parse(DEFAULT_FORMAT);
        assert_eq!(
            f.render(&line("loop started")),
            "[WARN] [1797434083.000000042] [sim.plant2]: loop started"
        );
        let f = ConsoleFormat::parse(
            "{time_as_nanoseconds} {severity} {name} {function_name} {file_name}:{line_number} \
             {unknown} {message} {",
        );
        assert_eq!(
            f.render(&line("m {x}")),
            "1797434083000000042 WARN sim.plant2 wagon_plant_node::run \
             wagon_plant/node/src/run.rs:108 {unknown} m {x} {"
        );
        let before_1970 = Line {
            time_ns: -1,
            ..line("")
        };
        assert_eq!(
            ConsoleFormat::parse("{time}").render(&before_1970),
            "-1.999999999"
        );
    }

    #[test]
    fn severities_and_names() {
        assert_eq!(Severity::parse("Warn"), Some(Severity::Warn));
        assert_eq!(Severity::parse("FATAL"), Some(Severity::Fatal));
        assert_eq!(Severity::parse("verbose"), None);
        assert_eq!(Severity::of(Level::Trace), Severity::Debug);
        let numbers: Vec<u8> = Severity::NAMES
            .iter()
            .map(|n| Severity::parse(n).unwrap() as u8)
            .collect();
        assert_eq!(
            numbers,
            [Log::DEBUG, Log::INFO, Log::WARN, Log::ERROR, Log::FATAL]
        );
        assert_eq!(logger_name("/", "wagon_plant"), "wagon_plant");
        assert_eq!(logger_name("/sim/a", "plant2"), "sim.a.plant2");
        assert!(is_node_code("wagon_plant_node::run") && is_node_code("pid_controller_node"));
        assert!(!is_node_code("rustdds::rtps") && !is_node_code("ros2_client"));
    }
}
