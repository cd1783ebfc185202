//! The `wagon_plant` node: integrates the wagon, owns the simulation clock, publishes the sensors.
//!
//! Lockstep (default): for each control step k the node publishes `/clock`, `/wagon/state`, the two
//! accelerometers and `/actuator/force` stamped t_k, then waits for `/track/irregularity` and (unless
//! the coupling is passive) `/actuator/force_command` stamped t_k, and integrates to t_{k+1}. Until
//! both answers are in it re-publishes step k every `resend_interval`, so a peer that joined late
//! still gets it; after `peer_timeout` it stops with an error naming the silent node and topic, or
//! with `on_peer_loss = continue` goes on without it (passive, or on a flat track) until it answers
//! again. With `busy_wait` > 0 it polls for the answers for up to that long each step instead of
//! sleeping until they come: one core busy, a shorter round trip where waking is slow.
//! Realtime: the node paces against the wall clock (× `rate`) and uses the latest inputs it has.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use futures::{FutureExt, StreamExt};
use ride_comfort::PeriodicComfort;
use smol::Timer;
use wagon_msgs::faults::{Faults, Reason, StampGate};
use wagon_msgs::msg::{Clock, DiagnosticArray, Imu, JointState, Time, WrenchStamped};
use wagon_msgs::{topics, wire};
use wagon_plant::{
    seconds, Actuator, Coupling, Plant, PlantInputs, StateSpace, StepClock, WagonParameters,
    BODY_NAMES, BOGIE, COACH,
};
use wagon_ros::node::{Allowed, ParamDecl, WagonNode};
use wagon_ros::params::ParamValue;
use wagon_ros::ros2_client::Publisher;
use wagon_ros::{context_from_env, RosArgs};

/// Parameters that are read once at start (the step grid and the run's shape).
const START_ONLY: [&str; 4] = [
    "physics_step",
    "control_period",
    "stepping",
    "comfort_window",
];

fn declarations() -> Vec<ParamDecl> {
    let mut decls: Vec<ParamDecl> = WagonParameters::default()
        .entries()
        .iter()
        .map(|&(name, unit, value)| {
            ParamDecl::new(name, value, format!("{name}, {unit} (Table 6.1 default)"))
                .allow(Allowed::positive())
        })
        .collect();
    decls.extend([
        ParamDecl::new(
            "coupling",
            Coupling::default().name(),
            "how the actuator force acts: passive | physical | paper",
        )
        .allow(Allowed::one_of(&["passive", "physical", "paper"])),
        ParamDecl::new(
            "actuator_bandwidth_hz",
            0.0,
            "first-order lag of the actuator, Hz (0 = ideal)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new("force_limit", 0.0, "actuator force limit, N (0 = none)")
            .allow(Allowed::non_negative()),
        ParamDecl::new(
            "stroke_limit",
            0.0,
            "actuator stroke limit on |x1 - x2|, m (0 = none)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new("physics_step", 1e-4, "integration step, s (read at start)")
            .allow(Allowed::positive()),
        ParamDecl::new(
            "control_period",
            1e-3,
            "control, sampling and publishing period, s (read at start)",
        )
        .allow(Allowed::positive()),
        ParamDecl::new("duration", 20.0, "sim time to run, s (0 = until stopped)")
            .allow(Allowed::non_negative()),
        ParamDecl::new(
            "stepping",
            "lockstep",
            "lockstep | realtime (read at start)",
        )
        .allow(Allowed::one_of(&["lockstep", "realtime"])),
        ParamDecl::new("rate", 1.0, "realtime only: sim seconds per wall second")
            .allow(Allowed::positive()),
        ParamDecl::new(
            "peer_timeout",
            10.0,
            "lockstep: give up on a silent peer after this long, s",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "on_peer_loss",
            "stop",
            "a peer silent for peer_timeout: stop (with an error naming it) | continue (passive for a lost controller, flat track for a lost track node, with a warning; a peer that answers again rejoins)",
        )
        .allow(Allowed::one_of(&["stop", "continue"])),
        ParamDecl::new(
            "startup_timeout",
            60.0,
            "lockstep: wait this long for the peers' first answer, s",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "resend_interval",
            0.5,
            "lockstep: re-publish an unanswered step after this long, s",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "busy_wait",
            0.0,
            "lockstep: poll for the peers' answers for up to this long each step before sleeping until they come, s (0 = sleep at once; keeps a core busy, and is faster where waking a sleeping core is slow, as in VMs)",
        )
        .allow(Allowed::non_negative()),
        ParamDecl::new(
            "comfort_window",
            ride_comfort::DEFAULT_COMFORT_WINDOW_S,
            "/ride/comfort: window of the running comfort figures, s (read at start)",
        )
        .allow(Allowed::positive()),
        ParamDecl::new(
            "wait_for_subscribers",
            0i64,
            "before step 0, wait until /wagon/state has this many subscribers (e.g. a recorder)",
        )
        .allow(Allowed::Integer {
            min: 0,
            max: i64::MAX,
        }),
    ]);
    decls
}

/// What the plant's parameters say, validated together.
struct Settings {
    model: StateSpace,
    actuator: Actuator,
}

/// What the parameters (`get` looks them up by name) say, checked together: the model and the
/// actuator they make, and the step grid. Also the plant's whole-set validator of `ros2 param set`.
fn settings(get: impl Fn(&str) -> Option<ParamValue>) -> Result<Settings, String> {
    let f64_of = |name: &str| get(name).and_then(|v| v.as_f64());
    let optional = |name: &str| f64_of(name).filter(|&v| v > 0.0);
    let mut parameters = WagonParameters::default();
    for (name, _, _) in WagonParameters::default().entries() {
        let value = f64_of(name).ok_or_else(|| format!("parameter `{name}` is missing"))?;
        parameters = parameters
            .with(name, value)
            .ok_or_else(|| format!("parameter `{name}` is unknown"))?
            .map_err(|e| e.to_string())?;
    }
    let coupling_name = get("coupling").and_then(|v| v.as_str().map(str::to_owned));
    let coupling = coupling_name
        .as_deref()
        .and_then(Coupling::from_name)
        .ok_or_else(|| format!("parameter `coupling` is {coupling_name:?}"))?;
    let actuator = Actuator {
        bandwidth_hz: optional("actuator_bandwidth_hz"),
        force_limit: optional("force_limit"),
        stroke_limit: optional("stroke_limit"),
    };
    actuator.validate().map_err(|e| e.to_string())?;
    let model = StateSpace::new(parameters, coupling).map_err(|e| e.to_string())?;
    let clock = StepClock::new(
        f64_of("control_period").unwrap_or(1e-3),
        f64_of("physics_step").unwrap_or(1e-4),
    )
    .map_err(|e| e.to_string())?;
    // What the plant itself refuses (the step with this actuator, ...).
    Plant::new(model.clone(), actuator, clock.physics_step()).map_err(|e| e.to_string())?;
    Ok(Settings { model, actuator })
}

struct Outputs {
    clock: Publisher<Clock>,
    state: Publisher<JointState>,
    coach: Publisher<Imu>,
    bogie: Publisher<Imu>,
    force: Publisher<WrenchStamped>,
}

impl Outputs {
    /// Publishes everything of the current step, stamped `stamp`: first what the peers answer to
    /// (`/clock` for the track, the coach accelerometer for the controller), so they start early.
    async fn publish(&self, plant: &Plant, stamp: Time) -> Result<(), String> {
        let motion = plant.motion();
        self.clock
            .async_publish(Clock { clock: stamp })
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::CLOCK.name))?;
        self.coach
            .async_publish(wire::accelerometer_message(
                stamp,
                wire::COACH_FRAME,
                motion.acceleration[COACH],
            ))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::COACH_ACCELEROMETER.name))?;
        self.state
            .async_publish(wire::wagon_state_message(
                stamp,
                motion.displacement,
                motion.velocity,
            ))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::WAGON_STATE.name))?;
        self.bogie
            .async_publish(wire::accelerometer_message(
                stamp,
                wire::BOGIE_FRAME,
                motion.acceleration[BOGIE],
            ))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::BOGIE_ACCELEROMETER.name))?;
        self.force
            .async_publish(wire::force_message(stamp, plant.applied_force()))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::ACTUATOR_FORCE.name))?;
        Ok(())
    }
}

/// `/ride/comfort`: running comfort figures of the coach and the bogie accelerometers (the samples
/// the plant publishes, one per control step), published once per second of sim time.
struct ComfortMonitor {
    figures: PeriodicComfort,
    publisher: Publisher<DiagnosticArray>,
}

impl ComfortMonitor {
    /// `None` (with a warning) when the control rate is too low for the Wk filter.
    fn new(
        publisher: Publisher<DiagnosticArray>,
        sample_rate_hz: f64,
        window_s: f64,
    ) -> Result<Option<ComfortMonitor>, String> {
        let bodies = [BODY_NAMES[COACH], BODY_NAMES[BOGIE]];
        match PeriodicComfort::new(
            &bodies,
            sample_rate_hz,
            window_s,
            wire::RIDE_COMFORT_PERIOD_NS,
        ) {
            Ok(figures) => Ok(Some(ComfortMonitor { figures, publisher })),
            Err(ride_comfort::ComfortError::SampleRateTooLow { .. }) => {
                log::warn!(
                    "{}: not published: the control rate {sample_rate_hz} Hz is too low for the ISO 2631-1 Wk filter",
                    topics::RIDE_COMFORT.name
                );
                Ok(None)
            }
            Err(e) => Err(format!("parameter `comfort_window`: {e}")),
        }
    }

    /// Adds step `stamp_ns`'s accelerations and publishes once a whole second of sim time is done.
    async fn sample(&mut self, plant: &Plant, stamp_ns: u64) -> Result<(), String> {
        let a = plant.motion().acceleration;
        let (due, refused) = self.figures.push(stamp_ns, &[a[COACH], a[BOGIE]]);
        for (body, e) in refused {
            log::warn!(
                "{}: {body} sample at t = {} s left out: {e}",
                topics::RIDE_COMFORT.name,
                seconds(stamp_ns)
            );
        }
        let Some(bodies) = due else {
            return Ok(());
        };
        self.publisher
            .async_publish(wire::ride_comfort_message(
                Time::from_nanos(stamp_ns),
                &bodies,
            ))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::RIDE_COMFORT.name))
    }
}

/// How long the plant waits after `wait_for_subscribers` is met before step 0.
const SUBSCRIBER_SETTLE: Duration = Duration::from_millis(500);

/// Rail heights while the track node is lost (`on_peer_loss = continue`): a flat track, m.
const FLAT_TRACK: [f64; 4] = [0.0; 4];

/// A peer the plant may give up waiting for (`on_peer_loss = continue`), and what it does then.
struct LostPeer {
    topic: &'static str,
    node: &'static str,
    /// What the plant goes on with, for the warning.
    fallback: &'static str,
    /// What the peer gives again when it rejoins, for the log.
    gives: &'static str,
    lost: bool,
}

impl LostPeer {
    fn lose(&mut self, k: u64, stamp_ns: u64, silent_s: f64) {
        self.lost = true;
        log::warn!(
            "no {} from /{} for step {k} (t = {} s) after {silent_s:.1} s: continuing {} (on_peer_loss = continue)",
            self.topic,
            self.node,
            seconds(stamp_ns),
            self.fallback
        );
    }

    fn rejoined(&mut self, stamp_ns: u64) {
        if std::mem::take(&mut self.lost) {
            log::info!(
                "/{} answers again at t = {} s: {} from it again",
                self.node,
                seconds(stamp_ns),
                self.gives
            );
        }
    }
}

/// Which peers the plant has given up waiting for.
struct Peers {
    rails: LostPeer,
    command: LostPeer,
}

impl Default for Peers {
    fn default() -> Peers {
        Peers {
            rails: LostPeer {
                topic: topics::TRACK_IRREGULARITY.name,
                node: topics::node_names::TRACK_INPUT,
                fallback: "on a flat track",
                gives: "rail heights",
                lost: false,
            },
            command: LostPeer {
                topic: topics::ACTUATOR_FORCE_COMMAND.name,
                node: topics::node_names::PID_CONTROLLER,
                fallback: "passive, no actuator force",
                gives: "actuator force",
                lost: false,
            },
        }
    }
}

/// Lockstep round-trip times in a fixed-size log-linear histogram (values below 128 ns exact,
/// above 64 buckets per octave: under 0.8 % error), so memory does not grow with the number of
/// steps (a `Vec` of every round trip was 16 B per step: 58 MB for an hour at 1 kHz).
struct RoundTrips {
    counts: Vec<u64>,
    n: u64,
    max_ns: u64,
}

impl RoundTrips {
    const SUB_BITS: u32 = 7;
    const HALF: usize = 1 << (Self::SUB_BITS - 1);

    fn new() -> RoundTrips {
        RoundTrips {
            counts: vec![0; Self::index(u64::MAX) + 1],
            n: 0,
            max_ns: 0,
        }
    }

    fn index(ns: u64) -> usize {
        if ns < 1 << Self::SUB_BITS {
            return ns as usize;
        }
        let shift = 64 - ns.leading_zeros() - Self::SUB_BITS;
        shift as usize * Self::HALF + (ns >> shift) as usize
    }

    /// The middle of bucket `i`, ns.
    fn value(i: usize) -> f64 {
        if i < 1 << Self::SUB_BITS {
            return i as f64;
        }
        let shift = i / Self::HALF - 1;
        let m = (i % Self::HALF + Self::HALF) as u64;
        ((m << shift) as f64) + ((1u64 << shift) as f64 - 1.0) / 2.0
    }

    fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.counts[Self::index(ns)] += 1;
        self.n += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The `q` quantile (as the sorted sample at index `(n - 1)·q`), µs.
    fn quantile_us(&self, q: f64) -> f64 {
        let rank = ((self.n - 1) as f64 * q) as u64;
        if rank + 1 >= self.n {
            return self.max_ns as f64 / 1e3;
        }
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return Self::value(i).min(self.max_ns as f64) / 1e3;
            }
        }
        self.max_ns as f64 / 1e3
    }
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,rustdds=warn"),
    )
    .init();
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            log::error!("{e}");
            eprintln!("wagon_plant: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let args = RosArgs::from_env().map_err(|e| e.to_string())?;
    // Bad parameters stop the node before it opens DDS.
    let start =
        wagon_ros::node::check_start(&args, topics::node_names::WAGON_PLANT, &declarations())
            .map_err(|e| e.to_string())?;
    settings(|n| start.get(n).cloned())?;
    let context = context_from_env().map_err(|e| e.to_string())?;
    let mut node = WagonNode::new(
        &context,
        &args,
        topics::node_names::WAGON_PLANT,
        &declarations(),
    )
    .map_err(|e| e.to_string())?;
    let initial = settings(|n| node.param(n))?;
    // `ros2 param set` is refused, with the reason, for a set the plant would not rebuild from,
    // and for a change of what is read at start only.
    let at_start: Vec<(&str, Option<ParamValue>)> =
        START_ONLY.iter().map(|&n| (n, node.param(n))).collect();
    node.params()
        .set_validator(move |candidate| {
            for (name, value) in &at_start {
                if candidate.get(*name) != value.as_ref() {
                    return Err(format!(
                        "parameter '{name}' is read at start only: restart the node to change it"
                    ));
                }
            }
            settings(|n| candidate.get(n).cloned()).map(|_| ())
        })
        .map_err(|e| e.to_string())?;
    let clock = StepClock::new(
        node.param_f64("control_period").unwrap_or(1e-3),
        node.param_f64("physics_step").unwrap_or(1e-4),
    )
    .map_err(|e| e.to_string())?;
    let mut plant = Plant::new(initial.model, initial.actuator, clock.physics_step())
        .map_err(|e| e.to_string())?;
    let lockstep = node
        .param("stepping")
        .and_then(|v| v.as_str().map(|s| s == "lockstep"))
        .unwrap_or(true);

    let e = |e: wagon_ros::Error| e.to_string();
    let outputs = Outputs {
        clock: node.publisher(&topics::CLOCK).map_err(e)?,
        state: node.publisher(&topics::WAGON_STATE).map_err(e)?,
        coach: node.publisher(&topics::COACH_ACCELEROMETER).map_err(e)?,
        bogie: node.publisher(&topics::BOGIE_ACCELEROMETER).map_err(e)?,
        force: node.publisher(&topics::ACTUATOR_FORCE).map_err(e)?,
    };
    let mut comfort = ComfortMonitor::new(
        node.publisher(&topics::RIDE_COMFORT).map_err(e)?,
        1.0 / clock.period(),
        node.param_f64("comfort_window")
            .unwrap_or(ride_comfort::DEFAULT_COMFORT_WINDOW_S),
    )?;
    let rails = node.subscription(&topics::TRACK_IRREGULARITY).map_err(e)?;
    let commands = node
        .subscription(&topics::ACTUATOR_FORCE_COMMAND)
        .map_err(e)?;
    let serve = node.serve_parameters().map_err(e)?;
    let shutdown = wagon_ros::shutdown::on_signal().map_err(e)?;
    // Refused input: counted per topic and reason, on /diagnostics once per second and at the end.
    let faults = Faults::new(node.fully_qualified_name());
    let diagnostics = std::sync::Arc::new(node.publisher(&topics::DIAGNOSTICS).map_err(e)?);

    let executor = smol::Executor::new();
    executor.spawn(serve).detach();
    executor
        .spawn(wagon_ros::diagnostics::publish_every(
            &faults,
            diagnostics.clone(),
        ))
        .detach();
    let mut rail_gate = StampGate::new(clock.period_ns());
    let mut command_gate = StampGate::new(clock.period_ns());
    let state_topic = node.resolve_topic(topics::WAGON_STATE.name);
    smol::block_on(executor.run(async {
        let mut shutdown = Box::pin(shutdown.fuse());
        let mut rails = Box::pin(rails.async_stream());
        let mut commands = Box::pin(commands.async_stream());
        let mut version = node.params().version();
        let started = Instant::now();

        let wanted = node.param("wait_for_subscribers").and_then(|v| v.as_i64()).unwrap_or(0) as usize;
        if wanted > 0 {
            let deadline = started + Duration::from_secs_f64(node.param_f64("startup_timeout").unwrap_or(60.0));
            while node.node.subscription_count(&state_topic) < wanted {
                if Instant::now() > deadline {
                    return Err(format!(
                        "only {} of the {wanted} subscribers of {state_topic} asked for by `wait_for_subscribers` appeared",
                        node.node.subscription_count(&state_topic)
                    ));
                }
                futures::select_biased! {
                    _ = shutdown.as_mut() => return Ok(()),
                    _ = FutureExt::fuse(Timer::after(Duration::from_millis(20))) => {}
                }
            }
            // Discovered is not yet matched: give both sides' writer-reader matching a moment, or
            // step 0 can reach a subscriber that has not matched this writer yet and be dropped.
            Timer::after(SUBSCRIBER_SETTLE).await;
        }

        // Realtime paces from step 0, not from the start-up (discovery, `wait_for_subscribers`).
        let stepping_from = Instant::now();
        // The steps per second count from the moment step 0 has its inputs: what comes before
        // (discovery of the peers, `wait_for_subscribers`, the first answer) is start-up, a fixed
        // cost that is reported apart and would otherwise lower the rate of a short run.
        let mut running_from: Option<Instant> = None;
        let duration = node.param_f64("duration").unwrap_or(20.0);
        let last_step = (duration > 0.0).then(|| clock.steps_for(duration));
        let mut latest_rails = [0.0; 4];
        let mut latest_command = 0.0;
        let mut last_input_at = Instant::now();
        let mut last_command_at = Instant::now();
        let mut peers = Peers::default();
        log::info!(
            "{} stepping, coupling {}, control period {} s, physics step {} s, duration {}",
            if lockstep { "lockstep" } else { "realtime" },
            plant.coupling().name(),
            clock.period(),
            clock.physics_step(),
            if duration > 0.0 { format!("{duration} s") } else { "unlimited".into() },
        );
        let mut round_trips = RoundTrips::new();
        let mut k: u64 = 0;
        loop {
            let stamp_ns = clock.stamp_ns(k);
            let stamp = Time::from_nanos(stamp_ns);
            if node.params().version() != version {
                version = node.params().version();
                match settings(|n| node.params().get(n)) {
                    Ok(s) => match plant.reconfigure(s.model, s.actuator) {
                        Ok(()) => log::info!("parameters changed at t = {} s: plant rebuilt", seconds(stamp_ns)),
                        Err(err) => log::error!("parameters changed but refused: {err}; keeping the previous plant"),
                    },
                    Err(err) => log::error!("parameters changed but refused: {err}; keeping the previous plant"),
                }
                for name in START_ONLY {
                    log::debug!("`{name}` is read at start only");
                }
            }
            outputs.publish(&plant, stamp).await?;
            if lockstep {
                rail_gate.offer(stamp_ns);
                command_gate.offer(stamp_ns);
            }
            if let Some(c) = comfort.as_mut() {
                c.sample(&plant, stamp_ns).await?;
            }
            if last_step == Some(k) {
                break;
            }
            let needs_command = plant.coupling() != Coupling::Passive;
            let continue_on_loss = node.param("on_peer_loss").and_then(|v| v.as_str().map(|s| s == "continue")).unwrap_or(false);
            let inputs = if lockstep {
                // A lost peer is not waited for: its fallback stands unless it answers this step.
                let mut got_rails = peers.rails.lost.then_some(FLAT_TRACK);
                let mut got_command = (!needs_command || peers.command.lost).then_some(0.0);
                let timeout_s = if k == 0 {
                    node.param_f64("startup_timeout").unwrap_or(60.0)
                } else {
                    node.param_f64("peer_timeout").unwrap_or(10.0)
                };
                let resend = Duration::from_secs_f64(node.param_f64("resend_interval").unwrap_or(0.5));
                let asked = Instant::now();
                let give_up = asked + Duration::from_secs_f64(timeout_s);
                // One timer for the whole wait, re-armed on a resend: async-io wakes its
                // reactor for every timer it registers, and a new one per received message
                // cost the loop two wake-ups a step.
                let mut resend_timer = Timer::at(Instant::now() + resend);
                let busy_until = asked + Duration::from_secs_f64(node.param_f64("busy_wait").unwrap_or(0.0));
                while got_rails.is_none() || got_command.is_none() {
                    // Busy waiting: the select is polled again at once, until the answers are
                    // in or the time is up. A sleeping thread costs a wake-up per message,
                    // which on a VM that halts idle cores is most of the round trip.
                    let mut poll_again = if Instant::now() < busy_until {
                        futures::future::Either::Left(smol::future::yield_now())
                    } else {
                        futures::future::Either::Right(futures::future::pending())
                    }
                    .fuse();
                    futures::select_biased! {
                        _ = shutdown.as_mut() => {
                            log::info!("interrupted at t = {} s", seconds(stamp_ns));
                            return Ok(());
                        }
                        m = rails.next().fuse() => match m {
                            Some(Ok((msg, _))) => match wire::parse_rail_heights(&msg) {
                                Ok((s, h)) => match rail_gate.check(s, stamp_ns) {
                                    Ok(()) if s == stamp_ns && (got_rails.is_none() || peers.rails.lost) => {
                                        peers.rails.rejoined(stamp_ns);
                                        got_rails = Some(h);
                                    }
                                    Ok(()) => log::debug!("rail heights for t = {} s again (an answer of a re-published step)", seconds(s)),
                                    Err((reason, what)) => faults.refuse(topics::TRACK_IRREGULARITY.name, reason, what),
                                },
                                Err(err) => faults.wire(topics::TRACK_IRREGULARITY.name, &err),
                            },
                            Some(Err(err)) => faults.refuse(topics::TRACK_IRREGULARITY.name, Reason::ReceiveError, format!("{err:?}")),
                            None => return Err(format!("{} subscription ended", topics::TRACK_IRREGULARITY.name)),
                        },
                        m = commands.next().fuse() => match m {
                            Some(Ok((msg, _))) => match wire::parse_force(topics::ACTUATOR_FORCE_COMMAND.name, &msg) {
                                Ok((s, f)) => match command_gate.check(s, stamp_ns) {
                                    Ok(()) if s == stamp_ns && needs_command && (got_command.is_none() || peers.command.lost) => {
                                        peers.command.rejoined(stamp_ns);
                                        got_command = Some(f);
                                    }
                                    Ok(()) => log::debug!("force command for t = {} s again (an answer of a re-published step)", seconds(s)),
                                    Err((reason, what)) => faults.refuse(topics::ACTUATOR_FORCE_COMMAND.name, reason, what),
                                },
                                Err(err) => faults.wire(topics::ACTUATOR_FORCE_COMMAND.name, &err),
                            },
                            Some(Err(err)) => faults.refuse(topics::ACTUATOR_FORCE_COMMAND.name, Reason::ReceiveError, format!("{err:?}")),
                            None => return Err(format!("{} subscription ended", topics::ACTUATOR_FORCE_COMMAND.name)),
                        },
                        _ = FutureExt::fuse(&mut resend_timer) => {
                            if Instant::now() >= give_up && continue_on_loss {
                                if got_rails.is_none() {
                                    peers.rails.lose(k, stamp_ns, timeout_s);
                                    got_rails = Some(FLAT_TRACK);
                                }
                                if got_command.is_none() {
                                    peers.command.lose(k, stamp_ns, timeout_s);
                                    got_command = Some(0.0);
                                }
                                continue;
                            }
                            if Instant::now() >= give_up {
                                let mut missing = Vec::new();
                                if got_rails.is_none() {
                                    missing.push(format!("{} from /{}", topics::TRACK_IRREGULARITY.name, topics::node_names::TRACK_INPUT));
                                }
                                if got_command.is_none() {
                                    missing.push(format!("{} from /{}", topics::ACTUATOR_FORCE_COMMAND.name, topics::node_names::PID_CONTROLLER));
                                }
                                return Err(format!(
                                    "lockstep: no {} for step {k} (t = {} s) within {timeout_s} s; is the node running?",
                                    missing.join(" and no "),
                                    seconds(stamp_ns),
                                ));
                            }
                            outputs.publish(&plant, stamp).await?;
                            rail_gate.offer(stamp_ns);
                            command_gate.offer(stamp_ns);
                            resend_timer.set_at(Instant::now() + resend);
                        }
                        _ = poll_again => {}
                    }
                }
                if k > 0 {
                    round_trips.record(asked.elapsed());
                }
                PlantInputs {
                    rail_heights: got_rails.unwrap_or_default(),
                    force_command: got_command.unwrap_or_default(),
                }
            } else {
                let rate = node.param_f64("rate").unwrap_or(1.0);
                let due = stepping_from + Duration::from_secs_f64(seconds(clock.stamp_ns(k + 1)) / rate);
                let mut due_timer = Timer::at(due);
                loop {
                    futures::select_biased! {
                        _ = shutdown.as_mut() => {
                            log::info!("interrupted at t = {} s", seconds(stamp_ns));
                            return Ok(());
                        }
                        m = rails.next().fuse() => if let Some(Ok((msg, _))) = m {
                            match wire::parse_rail_heights(&msg) {
                                Ok((s, h)) => match rail_gate.check(s, stamp_ns) {
                                    Ok(()) => { peers.rails.rejoined(s); latest_rails = h; last_input_at = Instant::now(); }
                                    Err((reason, what)) => faults.refuse(topics::TRACK_IRREGULARITY.name, reason, what),
                                },
                                Err(err) => faults.wire(topics::TRACK_IRREGULARITY.name, &err),
                            }
                        },
                        m = commands.next().fuse() => if let Some(Ok((msg, _))) = m {
                            match wire::parse_force(topics::ACTUATOR_FORCE_COMMAND.name, &msg) {
                                Ok((s, f)) => match command_gate.check(s, stamp_ns) {
                                    Ok(()) => { peers.command.rejoined(s); latest_command = f; last_command_at = Instant::now(); }
                                    Err((reason, what)) => faults.refuse(topics::ACTUATOR_FORCE_COMMAND.name, reason, what),
                                },
                                Err(err) => faults.wire(topics::ACTUATOR_FORCE_COMMAND.name, &err),
                            }
                        },
                        _ = FutureExt::fuse(&mut due_timer) => break,
                    }
                }
                let peer_timeout = node.param_f64("peer_timeout").unwrap_or(10.0);
                let silent = last_input_at.elapsed().as_secs_f64();
                if silent > peer_timeout && !peers.rails.lost {
                    if !continue_on_loss {
                        return Err(format!(
                            "realtime: no {} from /{} for {silent:.1} s",
                            topics::TRACK_IRREGULARITY.name,
                            topics::node_names::TRACK_INPUT
                        ));
                    }
                    peers.rails.lose(k, stamp_ns, silent);
                    latest_rails = FLAT_TRACK;
                }
                // A dead controller must not leave its last force applied.
                let silent = last_command_at.elapsed().as_secs_f64();
                if needs_command && silent > peer_timeout && !peers.command.lost {
                    if !continue_on_loss {
                        return Err(format!(
                            "realtime: no {} from /{} for {silent:.1} s",
                            topics::ACTUATOR_FORCE_COMMAND.name,
                            topics::node_names::PID_CONTROLLER
                        ));
                    }
                    peers.command.lose(k, stamp_ns, silent);
                    latest_command = 0.0;
                }
                PlantInputs {
                    rail_heights: latest_rails,
                    force_command: latest_command,
                }
            };
            running_from.get_or_insert_with(Instant::now);
            plant
                .advance(&inputs, clock.substeps())
                .map_err(|e| format!("step {k}: {e}"))?;
            k += 1;
        }
        let running_from = running_from.unwrap_or_else(Instant::now);
        let running = running_from.elapsed().as_secs_f64();
        log::info!(
            "finished {} s of sim time in {running:.2} s of wall time ({k} steps, {:.0} steps/s), after a start-up of {:.2} s (discovery and the inputs of step 0)",
            seconds(clock.stamp_ns(k)),
            k as f64 / running,
            (running_from - started).as_secs_f64(),
        );
        if !round_trips.is_empty() {
            let at = |q: f64| round_trips.quantile_us(q);
            log::info!(
                "lockstep round trip (publish step k to all inputs of step k), µs: p50 {:.0}, p90 {:.0}, p99 {:.0}, max {:.0}",
                at(0.5),
                at(0.9),
                at(0.99),
                at(1.0)
            );
        }
        if let Some(kib) = wagon_ros::shutdown::peak_rss_kib() {
            log::info!("peak resident memory {:.1} MB", kib as f64 / 1024.0);
        }
        if faults.total() > 0 {
            let counts: Vec<String> = faults.counts().iter().map(|(t, r, n)| format!("{t} {r}: {n}")).collect();
            log::warn!("refused {} messages: {}", faults.total(), counts.join(", "));
        }
        if let Err(err) = wagon_ros::diagnostics::publish(&faults, &diagnostics).await {
            log::warn!("{err}");
        }
        // Reliable delivery of the last step to slow subscribers needs the writers alive a little.
        Timer::after(Duration::from_millis(300)).await;
        Ok(())
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_quantiles_match_the_sorted_samples() {
        let mut h = RoundTrips::new();
        assert_eq!(h.counts.len(), 3776);
        let mut all: Vec<u64> = (0..20_000u64)
            .map(|i| (i * 7919) % 3_000_000 + i % 97)
            .collect();
        for &ns in &all {
            h.record(Duration::from_nanos(ns));
        }
        all.sort();
        for q in [0.0, 0.5, 0.9, 0.99, 1.0] {
            let exact = all[((all.len() - 1) as f64 * q) as usize] as f64 / 1e3;
            let got = h.quantile_us(q);
            assert!(
                (got - exact).abs() <= exact * 0.008 + 1e-3,
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(h.quantile_us(1.0), *all.last().unwrap() as f64 / 1e3);
        for ns in [0, 1, 127, 128, 129, 255, 256, 1 << 40, u64::MAX] {
            let i = RoundTrips::index(ns);
            assert!(RoundTrips::index(ns.saturating_add(1)) >= i);
            let v = RoundTrips::value(i);
            assert!(
                (v - ns as f64).abs() <= ns as f64 / 128.0 + 0.5,
                "{ns}: {v}"
            );
        }
    }
}
