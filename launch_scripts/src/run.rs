//! `wagon run`: a scenario as separate node processes over DDS, recorded to a bag.
//!
//! For each run of the scenario, `wagon run` writes an rcl params file, starts `track_input`,
//! `wagon_plant` and (for a controlled run) `pid_controller` as separate processes with
//! `--ros-args --params-file`, waits for the plant to finish its duration and stops the other
//! nodes with SIGTERM. A monitor node of its own subscribes every wagon topic (raw, with a deep
//! history so that it loses nothing while the plant runs ahead) and writes each sample, as the
//! bytes it received, into the run's bag `<out>/<run>/bag/` (rosbag2, MCAP; `metadata.yaml`
//! `custom_data` says which scenario and run it is, and the settling parameters). After the run
//! the table's series are read back from the bag by `wagon_bag_analysis`, the same code as
//! `wagon_bag analyze BAG`: the table `wagon run` prints is the bag's, and memory does not grow
//! with the run while it runs. With `--no-record` the samples go through the same decoding
//! straight into the rows instead.

use std::collections::BTreeMap;
use std::fs;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use pid_controller::AntiWindup;
use ride_comfort::report::TraceCsv;
use serde_yaml::{Mapping, Value};
use wagon_bag::{BagWriter, TopicSpec, WriterOptions};
use wagon_bag_analysis::{Assembler, BagRun, RunData, RunInfo, Signal};
use wagon_bag_transport::sample::BagTopics;
use wagon_msgs::topics;
use wagon_msgs::topics::TopicInfo;
use wagon_plant::BODY_NAMES;
use wagon_ros::node::WagonNode;
use wagon_ros::qos::TopicQos;
use wagon_ros::raw::{RawMessage, RawSubscription};
use wagon_ros::{context_from_env, RosArgs};

use crate::scenario::{RunConfig, Scenario};

/// Node name of the monitor that `wagon run` itself runs.
pub const MONITOR_NODE: &str = "wagon_run_monitor";

/// History depth of the monitor's subscriptions, per topic: 20 s of sim time at the 1 kHz control
/// rate, 5 s of wall time at ~4000 steps/s.
///
/// Two limits meet here. The plant does not wait for the monitor, and a reader drops the oldest
/// samples it has not taken once more than its depth are waiting: at the default depth of 100 a
/// monitor that fell 0.1 s of sim time behind on a busy machine lost samples (the run then fails
/// as incomplete; nothing is lost silently). And RustDDS keeps a reader's samples in its topic
/// cache, taken or not, up to the depth (about 500 B each): at the earlier depth of 1 000 000
/// the monitor grew by 3 KB per step, 300 MB over a 100 s run. At this depth its memory stops
/// growing after 20 000 steps, at about 7 topics × 20 000 × 500 B = 70 MB.
const MONITOR_DEPTH: usize = 20_000;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error("{what}: {source}")]
    Io {
        what: String,
        source: std::io::Error,
    },
    #[error("cannot start node `{node}` ({path}): {source}; build the workspace first (cargo build --release)")]
    Spawn {
        node: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("node `{node}` exited with {status} during run `{run}`; its last log lines ({log}):\n{tail}")]
    NodeFailed {
        node: &'static str,
        run: String,
        status: String,
        log: PathBuf,
        tail: String,
    },
    #[error("run `{run}`: {message}")]
    Incomplete { run: String, message: String },
    #[error("DDS: {0}")]
    Dds(String),
    #[error("bag: {0}")]
    Bag(String),
    #[error("scenario run `{run}` cannot be expressed as node parameters: {reason}")]
    Unsupported { run: String, reason: String },
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> RunError {
    let what = what.into();
    move |source| RunError::Io { what, source }
}

/// Where the node executables are: `WAGON_BIN_DIR`, else beside the running `wagon`.
pub fn node_bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("WAGON_BIN_DIR") {
        return PathBuf::from(dir);
    }
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_owned))
        .unwrap_or_else(|| PathBuf::from("."))
}

fn double(v: f64) -> Value {
    Value::Number(serde_yaml::Number::from(v))
}

fn section(entries: Vec<(&str, Value)>) -> Value {
    let mut params = Mapping::new();
    for (k, v) in entries {
        params.insert(Value::from(k), v);
    }
    let mut node = Mapping::new();
    node.insert(Value::from("ros__parameters"), Value::Mapping(params));
    Value::Mapping(node)
}

/// The parameters of each node for one run, as an rcl params file: the plant waits for
/// `extra_subscribers` subscribers of `/wagon/state` and busy-waits up to `busy_wait` s a step.
pub fn params_file(
    scenario: &Scenario,
    run: &RunConfig,
    extra_subscribers: i64,
    busy_wait: f64,
) -> Result<String, RunError> {
    let unsupported = |reason: String| RunError::Unsupported {
        run: run.name.clone(),
        reason,
    };
    // Track: the scenario's TrackConfig, flattened as the track_input node declares it.
    let track = serde_yaml::to_value(&scenario.track).map_err(|e| unsupported(e.to_string()))?;
    let mut track_entries = Vec::new();
    if let Value::Mapping(m) = track {
        for (k, v) in m {
            let key = k.as_str().unwrap_or_default().to_owned();
            match (key.as_str(), v) {
                ("psd", Value::Mapping(psd)) => {
                    for (pk, pv) in psd {
                        let name = match pk.as_str() {
                            Some("standard") => "psd_standard",
                            Some("class") => "fra_class",
                            Some("interference") => "ore_interference",
                            other => return Err(unsupported(format!("unknown psd key {other:?}"))),
                        };
                        track_entries.push((name.to_owned(), pv));
                    }
                }
                ("path", Value::String(p)) => {
                    let path = scenario.base_dir.join(p);
                    track_entries.push((key, Value::from(path.display().to_string())));
                }
                (_, v) => track_entries.push((key, v)),
            }
        }
    }
    let track_section = {
        let mut params = Mapping::new();
        for (k, v) in track_entries {
            params.insert(Value::from(k), v);
        }
        let mut node = Mapping::new();
        node.insert(Value::from("ros__parameters"), Value::Mapping(params));
        Value::Mapping(node)
    };

    let mut plant: Vec<(&str, Value)> = scenario
        .wagon
        .entries()
        .iter()
        .map(|&(name, _, value)| (name, double(value)))
        .collect();
    plant.extend([
        ("coupling", Value::from(run.coupling.name())),
        (
            "actuator_bandwidth_hz",
            double(run.actuator.bandwidth_hz.unwrap_or(0.0)),
        ),
        (
            "force_limit",
            double(run.actuator.force_limit.unwrap_or(0.0)),
        ),
        (
            "stroke_limit",
            double(run.actuator.stroke_limit.unwrap_or(0.0)),
        ),
        ("physics_step", double(scenario.physics_step)),
        ("control_period", double(scenario.control_period)),
        ("duration", double(scenario.duration)),
        ("stepping", Value::from("lockstep")),
        ("wait_for_subscribers", Value::from(extra_subscribers)),
        ("busy_wait", double(busy_wait)),
    ]);

    let mut file = Mapping::new();
    file.insert(
        Value::from(format!("/{}", topics::node_names::TRACK_INPUT)),
        track_section,
    );
    file.insert(
        Value::from(format!("/{}", topics::node_names::WAGON_PLANT)),
        section(plant),
    );
    if let Some(c) = scenario.controller_config(run)? {
        let limit = match (c.pid.output_min, c.pid.output_max) {
            (lo, hi) if lo == f64::NEG_INFINITY && hi == f64::INFINITY => 0.0,
            (lo, hi) if lo == -hi && hi > 0.0 => hi,
            (lo, hi) => {
                return Err(unsupported(format!(
                    "the pid_controller node takes a symmetric output_limit; output_min {lo} and output_max {hi} differ"
                )))
            }
        };
        let (anti_windup, tracking_time) = match c.pid.anti_windup {
            AntiWindup::None => ("none", 0.01),
            AntiWindup::Clamping => ("clamping", 0.01),
            AntiWindup::BackCalculation { tracking_time } => ("back_calculation", tracking_time),
        };
        let derivative_on =
            serde_yaml::to_value(c.pid.derivative_on).map_err(|e| unsupported(e.to_string()))?;
        let pid = vec![
            ("kp", double(c.pid.gains.kp)),
            ("ki", double(c.pid.gains.ki)),
            ("kd", double(c.pid.gains.kd)),
            ("output_limit", double(limit)),
            ("anti_windup", Value::from(anti_windup)),
            ("tracking_time", double(tracking_time)),
            (
                "derivative_filter_time",
                double(c.pid.derivative_filter_time),
            ),
            ("derivative_on", derivative_on),
            ("setpoint", double(c.setpoint)),
            ("actuator_gain", double(c.actuator_gain.unwrap_or(0.0))),
            (
                "secondary_damping",
                double(scenario.wagon.secondary_damping),
            ),
            ("feedback", Value::from(c.feedback.name())),
            ("leak_cutoff_hz", double(c.leak_cutoff_hz.unwrap_or(0.0))),
            ("control_period", double(scenario.control_period)),
        ];
        file.insert(
            Value::from(format!("/{}", topics::node_names::PID_CONTROLLER)),
            section(pid),
        );
    }
    serde_yaml::to_string(&Value::Mapping(file)).map_err(|e| unsupported(e.to_string()))
}

/// Where the monitor puts the messages of the current run.
enum Sink {
    /// Into the run's bag, as they arrive (raw bytes); the table is read back from the bag.
    Bag {
        writer: Box<BagWriter>,
        topics: BagTopics,
    },
    /// `--no-record`: straight into the rows of the table (the same decoding as from a bag).
    Live(Box<Assembler>),
}

/// What the monitor has taken of the current run: the sink, and a count per topic (for the
/// progress and to know when every answer is in).
struct Current {
    sink: Sink,
    counts: BTreeMap<&'static str, u64>,
    /// The first error writing to the sink (the run fails with it).
    failed: Option<String>,
}

impl Current {
    fn take(&mut self, topic: &TopicInfo, m: &RawMessage) {
        *self.counts.entry(topic.name).or_default() += 1;
        if self.failed.is_some() {
            return;
        }
        let result = match &mut self.sink {
            // The raw-sample-to-bag path of `wagon_bag record` (`wagon_bag_transport::sample`):
            // the topic added on its first sample, log time = when DDS received the sample,
            // publish time = the writer's source timestamp, as rosbag2 records them.
            Sink::Bag { writer, topics } => topics
                .write(writer, topic.name, || TopicSpec::wagon(topic), m)
                .map_err(|e| e.to_string()),
            Sink::Live(assembler) => assembler
                .push(topic.name, &m.data)
                .map_err(|e| e.to_string()),
        };
        if let Err(e) = result {
            self.failed = Some(e);
        }
    }

    fn count(&self, topic: &str) -> u64 {
        self.counts.get(topic).copied().unwrap_or(0)
    }
}

type Shared = Arc<Mutex<Option<Current>>>;

/// The monitor node of `wagon run`: a raw subscription to every wagon topic, each sample handed
/// as received (bytes) to the current run's [`Sink`].
///
/// A monitor (and DDS participant) of its own for each run: one that lived through the previous
/// run's peers sometimes failed to discover the next run's within a minute. Dropping it stops its
/// executor (and with it its subscriptions), then drops what it has not handed over: a bag writer
/// left there (a failed run) finishes its bag with what was received.
struct Monitor {
    current: Shared,
    stop: Option<smol::channel::Sender<()>>,
    executor_thread: Option<std::thread::JoinHandle<()>>,
    node: Arc<Mutex<WagonNode>>,
}

impl Monitor {
    /// Starts a monitor whose messages go to `sink`.
    fn start(sink: Sink) -> Result<Self, RunError> {
        let dds = |e: wagon_ros::Error| RunError::Dds(e.to_string());
        let context = context_from_env().map_err(|e| RunError::Dds(e.to_string()))?;
        let args = RosArgs::parse(["wagon"]).map_err(|e| RunError::Dds(e.to_string()))?;
        let mut node = WagonNode::new(&context, &args, MONITOR_NODE, &[]).map_err(dds)?;
        let current: Shared = Arc::new(Mutex::new(Some(Current {
            sink,
            counts: BTreeMap::new(),
            failed: None,
        })));
        let executor = Arc::new(smol::Executor::<'static>::new());
        // `/wagon/state` last: the plant starts once it has discovered the monitor's (and the
        // controller's) `/wagon/state` readers, and discovery announces a participant's readers
        // in the order they were created, so by then it knows the monitor's other readers too
        // and publishes step 0 to all of them.
        let mut all = topics::ALL_TOPICS.to_vec();
        all.sort_by_key(|t| t.name == topics::WAGON_STATE.name);
        for topic in all {
            let qos = TopicInfo {
                depth: MONITOR_DEPTH,
                ..topic
            }
            .qos();
            let subscription = RawSubscription::new(
                &context,
                Some(&node.node),
                topic.name,
                topic.type_name,
                &qos,
            )
            .map_err(dds)?;
            let current = current.clone();
            executor
                .spawn(async move {
                    let mut stream = std::pin::pin!(subscription.async_stream());
                    while let Some(item) = stream.next().await {
                        if let Ok(m) = item {
                            let mut c = current.lock().unwrap_or_else(|e| e.into_inner());
                            if let Some(c) = c.as_mut() {
                                c.take(&topic, &m);
                            }
                        }
                    }
                })
                .detach();
        }
        let serve = node.serve_parameters().map_err(dds)?;
        executor.spawn(serve).detach();
        let (stop, stopped) = smol::channel::bounded::<()>(1);
        let thread = std::thread::Builder::new()
            .name("wagon-run-monitor".into())
            .spawn(move || {
                smol::block_on(executor.run(async move {
                    let _ = stopped.recv().await;
                }))
            })
            .map_err(io("cannot start the monitor thread"))?;
        Ok(Self {
            current,
            stop: Some(stop),
            executor_thread: Some(thread),
            node: Arc::new(Mutex::new(node)),
        })
    }

    /// Stops handing messages over; what was taken.
    fn end(&self) -> Option<Current> {
        self.lock().take()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<Current>> {
        self.current.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn count(&self, topic: &str) -> u64 {
        self.lock().as_ref().map_or(0, |c| c.count(topic))
    }
}

impl Drop for Monitor {
    /// Ends the monitor's executor (and with it its subscriptions) before the node goes.
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(thread) = self.executor_thread.take() {
            let _ = thread.join();
        }
    }
}

/// The network namespace (as the pid of a process in it) that `WAGON_NODE_NETNS` assigns to a
/// node: `WAGON_NODE_NETNS=wagon_plant=1234,track_input=1240` starts each listed node with
/// `nsenter -t PID -n`, as if on another host. Unlisted nodes run where `wagon run` runs.
fn netns_of(node: &str) -> Option<String> {
    let spec = std::env::var("WAGON_NODE_NETNS").ok()?;
    spec.split(',')
        .filter_map(|pair| pair.split_once('='))
        .find(|(n, _)| n.trim() == node)
        .map(|(_, pid)| pid.trim().to_owned())
}

/// A node process with its log file; killed if dropped while still running.
struct NodeProcess {
    name: &'static str,
    child: Child,
    log: PathBuf,
}

impl NodeProcess {
    fn start(name: &'static str, params: &Path, dir: &Path) -> Result<Self, RunError> {
        let path = node_bin_dir().join(name);
        let log = dir.join(format!("{name}.log"));
        let mut file =
            fs::File::create(&log).map_err(io(format!("cannot create {}", log.display())))?;
        let netns = netns_of(name);
        {
            use std::io::Write as _;
            let place = netns.as_deref().map_or("here".to_owned(), |pid| {
                format!("in the network namespace of pid {pid}")
            });
            writeln!(file, "wagon run: starting {} {place}", path.display())
                .map_err(io(format!("cannot write {}", log.display())))?;
        }
        let err = file
            .try_clone()
            .map_err(io(format!("cannot open {}", log.display())))?;
        let mut command = match netns {
            Some(pid) => {
                let mut c = Command::new("nsenter");
                c.args(["-t", &pid, "-n", "--"]).arg(&path);
                c
            }
            None => Command::new(&path),
        };
        let child = command
            .args(["--ros-args", "--params-file"])
            .arg(params)
            .stdin(Stdio::null())
            .stdout(file)
            .stderr(err)
            .spawn()
            .map_err(|source| RunError::Spawn {
                node: name,
                path: path.clone(),
                source,
            })?;
        Ok(Self { name, child, log })
    }

    fn tail(&self) -> String {
        let text = fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }

    fn failure(&self, run: &str, status: std::process::ExitStatus) -> RunError {
        RunError::NodeFailed {
            node: self.name,
            run: run.to_owned(),
            status: status.to_string(),
            log: self.log.clone(),
            tail: self.tail(),
        }
    }

    /// SIGTERM, then SIGKILL after `grace`; returns the exit status.
    fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
        if let Ok(Some(status)) = self.child.try_wait() {
            return Some(status);
        }
        // SAFETY-free: `kill` with a pid we own; std has no SIGTERM, so use the kill command.
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        self.child.wait().ok()
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// How `wagon run` shows progress.
pub enum Progress {
    /// A progress bar on a terminal.
    Bar,
    /// A line every 10 % of the run (for logs and CI).
    Lines,
    Quiet,
}

impl Progress {
    pub fn for_stderr() -> Self {
        if std::io::stderr().is_terminal() {
            Progress::Bar
        } else {
            Progress::Lines
        }
    }
}

/// What `wagon run` does besides running the nodes.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Record every topic of each run to `<out>/<run>/bag/` (and compute the table from the bag).
    pub record: bool,
    /// Write each run's samples as CSV into this directory (`<run>.csv`).
    pub trace_csv: Option<PathBuf>,
    /// The plant's `busy_wait`, s (0: it sleeps while it waits for the answers).
    pub busy_wait: f64,
}

/// One run over DDS: its samples as the table and the figures need them, and its bag.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub run: RunConfig,
    /// The coach and bogie series and what was received, decoded as `wagon_bag analyze` does.
    pub data: RunData,
    /// The run's bag, when recorded.
    pub bag: Option<PathBuf>,
}

/// The bag directory of a run under `out_dir`.
pub fn bag_dir(out_dir: &Path, run: &RunConfig) -> PathBuf {
    out_dir.join(&run.name).join("bag")
}

/// What a run's bag says about it (`metadata.yaml` `custom_data`), for `wagon_bag analyze`.
pub fn run_info(scenario: &Scenario, run: &RunConfig) -> RunInfo {
    RunInfo {
        scenario: Some(scenario.name.clone()),
        run: run.name.clone(),
        coupling: Some(run.coupling.name().to_owned()),
        settle_after: Some(scenario.settle_after),
        settling_band: Some(scenario.settling_band),
        control_period: Some(scenario.control_period),
        physics_step: Some(scenario.physics_step),
        duration: Some(scenario.duration),
    }
}

/// Runs every run of `scenario` over DDS; node logs, params files and bags go under
/// `out_dir/<run>/`.
pub fn run_scenario(
    scenario: &Scenario,
    out_dir: &Path,
    options: &RunOptions,
    progress: &Progress,
) -> Result<Vec<RunResult>, RunError> {
    if let Some(dir) = &options.trace_csv {
        fs::create_dir_all(dir).map_err(io(format!(
            "cannot create trace directory {}",
            dir.display()
        )))?;
    }
    // Outside subscribers of `/wagon/state` the previous run's monitor saw (a collector that
    // stays for every run): the next run's monitor gives discovery a moment to find them again.
    let mut outside = 0;
    scenario
        .runs
        .iter()
        .map(|run| run_one(scenario, run, out_dir, options, progress, &mut outside))
        .collect()
}

fn run_one(
    scenario: &Scenario,
    run: &RunConfig,
    out_dir: &Path,
    options: &RunOptions,
    progress: &Progress,
    outside: &mut i64,
) -> Result<RunResult, RunError> {
    let clock = scenario
        .clock()
        .map_err(|source| crate::scenario::ScenarioError::Plant {
            origin: scenario.origin.clone(),
            run: run.name.clone(),
            source,
        })?;
    let controlled = scenario.controller_config(run)?.is_some();
    let dir = out_dir.join(&run.name);
    fs::create_dir_all(&dir).map_err(io(format!("cannot create {}", dir.display())))?;
    // The plant starts once the monitor (and a controller, which also follows /wagon/state) listen,
    // and any other subscriber there already is (below).
    let subscribers = 1 + i64::from(controlled);
    let params = dir.join("params.yaml");
    fs::write(
        &params,
        params_file(scenario, run, subscribers, options.busy_wait)?,
    )
    .map_err(io(format!("cannot write {}", params.display())))?;

    // The topics of the run, each of which has one message per step.
    let mut run_topics = vec![
        topics::CLOCK.info(),
        topics::TRACK_IRREGULARITY.info(),
        topics::WAGON_STATE.info(),
        topics::COACH_ACCELEROMETER.info(),
        topics::BOGIE_ACCELEROMETER.info(),
        topics::ACTUATOR_FORCE.info(),
    ];
    let mut signals = vec![
        Signal::State,
        Signal::Coach,
        Signal::Bogie,
        Signal::Force,
        Signal::Rails,
    ];
    if controlled {
        run_topics.push(topics::ACTUATOR_FORCE_COMMAND.info());
        signals.push(Signal::Command);
    }
    let info = run_info(scenario, run);
    let csv_path = options
        .trace_csv
        .as_ref()
        .map(|d| d.join(format!("{}.csv", run.name)));
    let bag = options.record.then(|| bag_dir(out_dir, run));
    let sink = match &bag {
        Some(dir) => Sink::Bag {
            writer: Box::new(
                BagWriter::create(
                    dir,
                    WriterOptions {
                        overwrite: true,
                        custom_data: info.to_custom_data(),
                        ..WriterOptions::default()
                    },
                )
                .map_err(|e| RunError::Bag(e.to_string()))?,
            ),
            topics: BagTopics::default(),
        },
        None => {
            let csv = csv_path
                .as_deref()
                .map(|p| TraceCsv::create(p, &BODY_NAMES))
                .transpose()
                .map_err(io("cannot write the trace"))?;
            Sink::Live(Box::new(Assembler::new(
                info.clone(),
                format!("run `{}` over DDS", run.name),
                clock.period_ns(),
                &signals,
                csv,
            )))
        }
    };
    // The monitor hears every topic before the nodes start (see below for the plant).
    let monitor = Monitor::start(sink)?;

    let mut peers = vec![NodeProcess::start(
        topics::node_names::TRACK_INPUT,
        &params,
        &dir,
    )?];
    if controlled {
        peers.push(NodeProcess::start(
            topics::node_names::PID_CONTROLLER,
            &params,
            &dir,
        )?);
    }
    // The monitor must hear every answer from step 0 on: start the plant only once the monitor has
    // discovered the peers' publishers (and they, at the same moment, its subscriptions).
    let mut needed = vec![topics::TRACK_IRREGULARITY.name];
    if controlled {
        needed.push(topics::ACTUATOR_FORCE_COMMAND.name);
    }
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let missing: Vec<&str> = {
            let node = monitor.node.lock().unwrap_or_else(|e| e.into_inner());
            needed
                .iter()
                .copied()
                .filter(|t| node.node.publisher_count(t) == 0)
                .collect()
        };
        if missing.is_empty() {
            break;
        }
        for peer in &mut peers {
            if let Some(status) = peer
                .child
                .try_wait()
                .map_err(io("cannot wait for a node"))?
            {
                return Err(peer.failure(&run.name, status));
            }
        }
        if Instant::now() > deadline {
            return Err(RunError::Incomplete {
                run: run.name.clone(),
                message: format!(
                    "no publisher of {} appeared within 60 s",
                    missing.join(", ")
                ),
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    // Subscribers that joined before the run (an rclpy collector, `ros2 bag record`) get every
    // step too: the plant waits for all the `/wagon/state` readers there are now (the count the
    // monitor sees includes its own).
    let count = || {
        let node = monitor.node.lock().unwrap_or_else(|e| e.into_inner());
        node.node.subscription_count(topics::WAGON_STATE.name) as i64
    };
    let expected = subscribers + *outside;
    let rediscover = Instant::now() + Duration::from_secs(5);
    while count() < expected && Instant::now() < rediscover {
        std::thread::sleep(Duration::from_millis(20));
    }
    let present = count();
    *outside = (present - subscribers).max(0);
    if present > subscribers {
        fs::write(
            &params,
            params_file(scenario, run, present, options.busy_wait)?,
        )
        .map_err(io(format!("cannot write {}", params.display())))?;
    }
    let mut plant = NodeProcess::start(topics::node_names::WAGON_PLANT, &params, &dir)?;

    let steps = clock.steps_for(scenario.duration);
    let bar = match progress {
        Progress::Bar => {
            let bar = indicatif::ProgressBar::new(steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>10} [{bar:40}] {msg} ({elapsed}, eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_prefix(run.name.clone());
            Some(bar)
        }
        _ => None,
    };
    let mut next_line = 0.0;
    let status = loop {
        if let Some(status) = plant
            .child
            .try_wait()
            .map_err(io("cannot wait for wagon_plant"))?
        {
            break status;
        }
        for peer in &mut peers {
            if let Some(status) = peer
                .child
                .try_wait()
                .map_err(io("cannot wait for a node"))?
            {
                return Err(peer.failure(&run.name, status));
            }
        }
        let t = match monitor.count(topics::WAGON_STATE.name) {
            0 => 0.0,
            n => clock.time(n - 1),
        };
        let fraction = t / scenario.duration;
        match (progress, &bar) {
            (Progress::Bar, Some(bar)) => {
                bar.set_position((fraction * steps as f64) as u64);
                bar.set_message(format!("t = {t:.2} / {} s", scenario.duration));
            }
            (Progress::Lines, _) if fraction >= next_line => {
                eprintln!(
                    "wagon run: {}: t = {t:.2} s of {} s",
                    run.name, scenario.duration
                );
                next_line += 0.1;
            }
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if !status.success() {
        return Err(plant.failure(&run.name, status));
    }

    // Every step's messages, including the answers to the last step, before the peers stop.
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        let complete = run_topics.iter().all(|t| monitor.count(t.name) > steps);
        if complete || Instant::now() > deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    for peer in &mut peers {
        match peer.stop(Duration::from_secs(5)) {
            Some(s) if s.success() => {}
            Some(s) => return Err(peer.failure(&run.name, s)),
            None => {}
        }
    }

    let incomplete = |message: String| RunError::Incomplete {
        run: run.name.clone(),
        message,
    };
    let taken = monitor
        .end()
        .ok_or_else(|| incomplete("the monitor took nothing".into()))?;
    if let Some(e) = taken.failed {
        return Err(match bag {
            Some(_) => RunError::Bag(e),
            None => incomplete(e),
        });
    }
    let data = match taken.sink {
        Sink::Bag { writer, .. } => {
            let dir = writer.dir().to_owned();
            let metadata = writer.finish().map_err(|e| RunError::Bag(e.to_string()))?;
            eprintln!(
                "wagon run: {}: recorded {} messages on {} topics to {}",
                run.name,
                metadata.message_count,
                metadata.topics.len(),
                dir.display()
            );
            BagRun::open(&dir)
                .and_then(|b| b.read(csv_path.as_deref()))
                .map_err(|e| RunError::Bag(e.to_string()))?
        }
        Sink::Live(assembler) => assembler
            .finish()
            .map_err(|e| RunError::Bag(e.to_string()))?,
    };
    data.check_complete(&signals)
        .map_err(|e| incomplete(format!("the monitor did not receive every step: {e}")))?;
    if data.first_step != Some(0) || data.last_step != Some(steps) {
        return Err(incomplete(format!(
            "the monitor received steps {:?} to {:?}, not 0 to {steps}",
            data.first_step, data.last_step
        )));
    }
    Ok(RunResult {
        run: run.clone(),
        data,
        bag,
    })
}
