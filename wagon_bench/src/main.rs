//! `wagon_bench`: times the in-process hot paths and prints JSON, for `tests/bench/run.sh`.
//!
//! ```text
//! wagon_bench model                                   the paper loop's model, grid, controller, track
//! wagon_bench closed-loop [--duration S] [--reps N] [--trace FILE]
//! wagon_bench plant [--steps N] [--reps N]            bare ZOH plant stepping, paper coupling
//! wagon_bench tune [--reps N]                         Ziegler-Nichols: time to find Ku and Tu
//! ```
//!
//! Every timing is the wall time of one repetition (after one untimed warm-up), on one thread;
//! the JSON gives every repetition and their median.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use pid_controller::ziegler_nichols::find_ultimate_point;
use serde_json::{json, Value};
use wagon_bench::{median, PaperLoop, PAPER_DURATION, TUNER_MAX_GAIN};
use wagon_plant::{Actuator, Plant, PlantInputs};

const USAGE: &str =
    "usage: wagon_bench model | closed-loop [--duration S] [--reps N] [--trace FILE] \
                     | plant [--steps N] [--reps N] | tune [--reps N]";

struct Args {
    reps: usize,
    duration: f64,
    steps: u64,
    trace: Option<String>,
}

fn parse(rest: &[String]) -> Result<Args, String> {
    let mut args = Args {
        reps: 5,
        duration: PAPER_DURATION,
        steps: 2_000_000,
        trace: None,
    };
    let mut it = rest.iter();
    while let Some(flag) = it.next() {
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value; {USAGE}"))?;
        let bad = |e: &dyn std::fmt::Display| format!("{flag} {value}: {e}");
        match flag.as_str() {
            "--reps" => args.reps = value.parse().map_err(|e| bad(&e))?,
            "--duration" => args.duration = value.parse().map_err(|e| bad(&e))?,
            "--steps" => args.steps = value.parse().map_err(|e| bad(&e))?,
            "--trace" => args.trace = Some(value.clone()),
            _ => return Err(format!("unknown option {flag}; {USAGE}")),
        }
    }
    if args.reps == 0 {
        return Err("--reps must be at least 1".into());
    }
    if !(args.duration.is_finite() && args.duration > 0.0) {
        return Err("--duration must be a positive number of seconds".into());
    }
    Ok(args)
}

/// CPU time of this process, s (all threads; the work here runs on one).
#[allow(unsafe_code)] // one libc call; std has no process CPU clock
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid, exclusively borrowed `t`.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Wall and CPU seconds of each timed repetition, and the last result.
struct Timed<T> {
    wall: Vec<f64>,
    cpu: Vec<f64>,
    last: T,
}

impl<T> Timed<T> {
    /// The timing fields of the JSON: every repetition and the medians.
    fn json(&self) -> Value {
        json!({
            "reps": self.wall.len(),
            "seconds": self.wall,
            "cpu_seconds": self.cpu,
            "median_s": median(&self.wall),
            "median_cpu_s": median(&self.cpu),
        })
    }
}

/// Runs `work` once untimed, then `reps` times timed.
fn time<T>(reps: usize, mut work: impl FnMut() -> T) -> Timed<T> {
    let mut last = black_box(work());
    let (mut wall, mut cpu) = (Vec::with_capacity(reps), Vec::with_capacity(reps));
    for _ in 0..reps {
        let (start, start_cpu) = (Instant::now(), cpu_seconds());
        last = black_box(work());
        cpu.push(cpu_seconds() - start_cpu);
        wall.push(start.elapsed().as_secs_f64());
    }
    Timed { wall, cpu, last }
}

/// `fields` with the timing fields of `timed` added.
fn with_timing<T>(mut fields: Value, timed: &Timed<T>) -> Value {
    if let (Value::Object(map), Value::Object(timing)) = (&mut fields, timed.json()) {
        map.extend(timing);
    }
    fields
}

fn closed_loop(args: &Args) -> Result<Value, String> {
    let paper = PaperLoop::new();
    let timed = time(args.reps, || paper.coach_displacement(args.duration));
    let trace = &timed.last;
    if let Some(path) = &args.trace {
        let text = serde_json::to_string(trace).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{path}: {e}"))?;
    }
    let control_steps = paper.steps_for(args.duration);
    let fields = json!({
        "name": "closed_loop",
        "what": "the paper's PID run in process: exact ZOH plant at 1e-4 s, PID + accelerometer estimator at 1e-3 s",
        "duration": args.duration,
        "control_steps": control_steps,
        "physics_steps": control_steps * u64::from(paper.clock.substeps()),
        "peak_abs_coach_displacement": trace.iter().fold(0.0f64, |m, x| m.max(x.abs())),
    });
    Ok(with_timing(fields, &timed))
}

fn plant(args: &Args) -> Result<Value, String> {
    let paper = PaperLoop::new();
    let substeps = paper.clock.substeps();
    let calls = args.steps.div_ceil(u64::from(substeps));
    let inputs = PlantInputs {
        rail_heights: [1.0, 0.0, 0.0, 0.0],
        force_command: 1e4,
    };
    let timed = time(args.reps, || {
        let mut p = Plant::new(
            paper.model.clone(),
            Actuator::default(),
            paper.clock.physics_step(),
        )
        .expect("valid plant");
        for _ in 0..calls {
            p.advance(black_box(&inputs), substeps)
                .expect("finite inputs");
        }
        p.state()[0]
    });
    let steps = calls * u64::from(substeps);
    let fields = json!({
        "name": "plant",
        "what": "bare plant stepping: exact ZOH, 12 states, paper coupling, advance() over 10 physics steps per call",
        "physics_steps": steps,
        "steps_per_s": steps as f64 / median(&timed.wall),
        "steps_per_cpu_s": steps as f64 / median(&timed.cpu),
        "final_coach_displacement": timed.last,
    });
    Ok(with_timing(fields, &timed))
}

fn tune(args: &Args) -> Result<Value, String> {
    let paper = PaperLoop::new();
    let gain = 2.0 * paper.parameters.secondary_damping;
    let timed = time(args.reps, || {
        find_ultimate_point(black_box(&paper.model), gain, TUNER_MAX_GAIN)
    });
    let point = timed.last.clone().map_err(|e| e.to_string())?;
    let fields = json!({
        "name": "tune",
        "what": "Ziegler-Nichols on the paper coupling: Ku and Tu from the closed-loop poles (wagon tune)",
        "ultimate_gain": point.ultimate_gain,
        "ultimate_period": point.ultimate_period,
    });
    Ok(with_timing(fields, &timed))
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let result = match argv.split_first() {
        Some((cmd, rest)) => parse(rest).and_then(|args| match cmd.as_str() {
            "model" => Ok(PaperLoop::new().description()),
            "closed-loop" => closed_loop(&args),
            "plant" => plant(&args),
            "tune" => tune(&args),
            _ => Err(format!("unknown command {cmd}; {USAGE}")),
        }),
        None => Err(USAGE.to_string()),
    };
    match result {
        Ok(v) => {
            println!("{v:#}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("wagon_bench: {e}");
            ExitCode::FAILURE
        }
    }
}
