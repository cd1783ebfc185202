//! `wagon optimize SPEC.yaml --out TUNED.yaml`: the values of a run's parameters (controller
//! gains, any scenario key) that minimise the mean of one of its comfort figures over a set of
//! seeded random tracks, by argmin's Nelder–Mead; each candidate's seeds run in parallel (rayon).
//!
//! The search moves in the unit cube of the parameters' bounds (linear or logarithmic per
//! parameter, [`spec::Scale`]). Outside the cube a candidate runs at the nearest point inside,
//! and limits are kept by a penalty on the objective J (the mean over the seeds):
//!
//! cost = J · (1 + [`PENALTY`] · (d + Σₖ max(0, c̄ₖ / maxₖ − 1)))
//!
//! with d the L1 distance outside the cube and c̄ₖ the mean of the k-th constrained figure: a
//! limit exceeded by 10 % costs as much as a doubled objective, so the optimum keeps the limits
//! unless they cannot be kept. A candidate any of whose runs fails (an unstable loop, a value the
//! scenario refuses) costs +∞. The cost is that of a scenario the user can run again: the tuned
//! file `--out` writes gives the reported figures to the bit.

pub mod spec;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde_json::json;
use serde_yaml::Value;

use crate::sweep::base::BaseScenario;
use crate::sweep::overrides;
use crate::sweep::spec::SEED_KEY;
use spec::{OptimizeSpec, Parameter};

/// The command line of `wagon optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct OptimizeArgs {
    /// The optimize spec (YAML): `base`, `run`, `parameters`, `seeds`, `objective`,
    /// `constraints`, `max_iterations`.
    pub spec: PathBuf,
    /// Where to write the base scenario with the best values set (every run kept, so that
    /// `wagon simulate TUNED.yaml` compares the tuned run with the others).
    #[arg(long, value_name = "TUNED.yaml")]
    pub out: PathBuf,
    /// Runs at a time (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub jobs: Option<u64>,
    /// Print the result as JSON on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The weight of a limit's relative excess (and of the distance outside the bounds) against the
/// objective; see the module's formula.
pub const PENALTY: f64 = 10.0;

/// The first simplex: the start and, along each parameter, a step of this fraction of its bounds
/// (towards the inside).
const INITIAL_STEP: f64 = 0.25;

/// The search stops when its simplex's costs differ (standard deviation) by less than this
/// fraction of the start's objective.
const COST_TOLERANCE: f64 = 1e-4;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// One candidate the search evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The parameters' values, in the spec's order.
    pub values: Vec<f64>,
    /// The objective's mean over the seeds (`None` when a run failed).
    pub objective: Option<f64>,
    /// Each constrained figure's mean over the seeds.
    pub constraints: Vec<Option<f64>>,
    pub cost: f64,
    /// The first failed run's error.
    pub error: Option<String>,
}

/// The objective and the constrained figures, as column indices of a base scenario's figures.
struct Columns {
    objective: usize,
    constraints: Vec<usize>,
}

/// The figures of a candidate, averaged over the seeds: one mean per column asked for, or the
/// first error of a run.
fn seed_means(
    base: &BaseScenario,
    point: &[(&str, &Value)],
    seeds: u64,
    columns: &[usize],
) -> std::result::Result<Vec<f64>, String> {
    let per_seed: Vec<std::result::Result<Vec<f64>, String>> = (1..=seeds)
        .into_par_iter()
        .map(|seed| {
            let seed_value = Value::from(seed);
            let mut point = point.to_vec();
            point.push((SEED_KEY, &seed_value));
            let result = base.run(&point, &format!("{} ({SEED_KEY} {seed})", base.origin));
            if let Some(e) = result.errors.first() {
                return Err(format!("{SEED_KEY} {seed}: {e}"));
            }
            columns
                .iter()
                .map(|&c| {
                    result.figures[c]
                        .ok_or_else(|| format!("{SEED_KEY} {seed}: a figure has no value"))
                })
                .collect()
        })
        .collect();
    let mut sums = vec![0.0; columns.len()];
    for figures in per_seed {
        for (sum, value) in sums.iter_mut().zip(figures?) {
            *sum += value;
        }
    }
    Ok(sums.into_iter().map(|s| s / seeds as f64).collect())
}

/// The problem argmin minimises: the tuned run alone, its evaluations logged and remembered (a
/// simplex revisits points).
struct Problem<'a> {
    base: &'a BaseScenario,
    spec: &'a OptimizeSpec,
    columns: Columns,
    pool: &'a rayon::ThreadPool,
    log: &'a Mutex<Vec<Evaluation>>,
    seen: Mutex<HashMap<Vec<u64>, f64>>,
    /// The start in the unit cube and its values: mapped back through a logarithm the start
    /// would lose its last bits, and no longer be the base scenario's run it is compared with.
    start: (Vec<f64>, Vec<f64>),
}

impl Problem<'_> {
    fn evaluate(&self, values: &[f64], outside: f64) -> Evaluation {
        let numbers: Vec<Value> = values.iter().map(|&v| Value::from(v)).collect();
        let point: Vec<(&str, &Value)> = self
            .spec
            .parameters
            .iter()
            .map(|p| p.key.as_str())
            .zip(&numbers)
            .collect();
        let mut columns = vec![self.columns.objective];
        columns.extend(&self.columns.constraints);
        let means = self
            .pool
            .install(|| seed_means(self.base, &point, self.spec.seeds, &columns));
        match means {
            Ok(means) => {
                let objective = means[0];
                let excess: f64 = self
                    .spec
                    .constraints
                    .iter()
                    .zip(&means[1..])
                    .map(|(c, &mean)| (mean / c.max - 1.0).max(0.0))
                    .sum();
                Evaluation {
                    values: values.to_vec(),
                    objective: Some(objective),
                    constraints: means[1..].iter().copied().map(Some).collect(),
                    cost: objective * (1.0 + PENALTY * (outside + excess)),
                    error: None,
                }
            }
            Err(e) => Evaluation {
                values: values.to_vec(),
                objective: None,
                constraints: vec![None; self.spec.constraints.len()],
                cost: f64::INFINITY,
                error: Some(e),
            },
        }
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let inside: Vec<f64> = unit.iter().map(|u| u.clamp(0.0, 1.0)).collect();
        let outside: f64 = unit.iter().zip(&inside).map(|(u, i)| (u - i).abs()).sum();
        let key: Vec<u64> = unit.iter().map(|u| u.to_bits()).collect();
        if let Some(&cost) = self.seen.lock().expect("not poisoned").get(&key) {
            return Ok(cost);
        }
        let values: Vec<f64> = self
            .spec
            .parameters
            .iter()
            .zip(&inside)
            .zip(self.start.0.iter().zip(&self.start.1))
            .map(|((p, &u), (&start_u, &start_value))| {
                if u == start_u {
                    start_value
                } else {
                    p.value_at(u)
                }
            })
            .collect();
        let evaluation = self.evaluate(&values, outside);
        let cost = evaluation.cost;
        self.seen.lock().expect("not poisoned").insert(key, cost);
        self.log.lock().expect("not poisoned").push(evaluation);
        Ok(cost)
    }
}

/// A baseline: one of the base scenario's runs as it is, on the same seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    pub run: String,
    pub objective: std::result::Result<f64, String>,
}

/// What `wagon optimize` found.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    pub best: Evaluation,
    pub start: Evaluation,
    pub baselines: Vec<Baseline>,
    pub evaluations: usize,
    pub iterations: u64,
    pub stopped_because: String,
}

/// The column of `<run>.<figure>` in the base's figures; the error lists the run's figures.
fn column(base: &BaseScenario, run: &str, figure: &str, role: &str) -> Result<usize> {
    let columns = base.figure_columns();
    let wanted = format!("{run}.{figure}");
    columns.iter().position(|c| *c == wanted).ok_or_else(|| {
        let prefix = format!("{run}.");
        let known: Vec<&str> = columns
            .iter()
            .filter_map(|c| c.strip_prefix(&prefix))
            .collect();
        format!(
            "{role} `{figure}` is not a figure of run `{run}`; its figures are {}",
            known.join(", ")
        )
        .into()
    })
}

/// The search's start, in the unit cube and as a value: the spec's `start`, else the base
/// scenario's value, else the middle of the bounds.
fn start(parameter: &Parameter, tree: &Value) -> Result<(f64, f64)> {
    let value = match (parameter.start, overrides::get(tree, &parameter.key).and_then(Value::as_f64)) {
        (Some(start), _) => start,
        (None, Some(v)) if (parameter.from..=parameter.to).contains(&v) => v,
        (None, Some(v)) => {
            return Err(format!(
                "parameter `{}`: the base scenario's value {v} is outside the bounds [{}, {}]; give `start`",
                parameter.key, parameter.from, parameter.to
            )
            .into())
        }
        (None, None) => parameter.value_at(0.5),
    };
    Ok((parameter.unit_of(value), value))
}

/// Runs the search of a parsed spec on `base` (the whole base scenario).
pub fn optimize(
    spec: &OptimizeSpec,
    base: &BaseScenario,
    pool: &rayon::ThreadPool,
) -> Result<Optimum> {
    let tuned = base.only_run(&spec.run)?;
    let columns = Columns {
        objective: column(&tuned, &spec.run, &spec.objective, "the objective")?,
        constraints: spec
            .constraints
            .iter()
            .map(|c| column(&tuned, &spec.run, &c.figure, "the constraint"))
            .collect::<Result<_>>()?,
    };
    let starts: Vec<(f64, f64)> = spec
        .parameters
        .iter()
        .map(|p| start(p, base.tree()))
        .collect::<Result<_>>()?;
    let (start, start_values): (Vec<f64>, Vec<f64>) = starts.into_iter().unzip();
    for (p, &v) in spec.parameters.iter().zip(&start_values) {
        let value = Value::from(v);
        tuned
            .with(&[(&p.key, &value)], &tuned.origin)
            .map_err(|e| format!("parameter `{}`: refused by the scenario: {e}", p.key))?;
    }

    let log = Mutex::new(Vec::new());
    let problem = Problem {
        base: &tuned,
        spec,
        columns,
        pool,
        log: &log,
        seen: Mutex::new(HashMap::new()),
        start: (start.clone(), start_values),
    };
    problem.cost(&start)?;
    let start_evaluation = log.lock().expect("not poisoned")[0].clone();
    let start_objective = match (&start_evaluation.objective, &start_evaluation.error) {
        (Some(j), _) => *j,
        (None, e) => {
            return Err(format!(
                "the start ({}) fails: {}",
                describe(&spec.parameters, &start_evaluation.values),
                e.as_deref().unwrap_or("no value")
            )
            .into())
        }
    };
    let mut simplex = vec![start.clone()];
    for i in 0..start.len() {
        let mut vertex = start.clone();
        vertex[i] += if vertex[i] + INITIAL_STEP <= 1.0 {
            INITIAL_STEP
        } else {
            -INITIAL_STEP
        };
        simplex.push(vertex);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(COST_TOLERANCE * start_objective.abs().max(f64::MIN_POSITIVE))?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(spec.max_iterations))
        .run()?;
    let iterations = result.state().get_iter();
    let stopped_because = result.state().get_termination_status().to_string();

    let log = log.into_inner().expect("not poisoned");
    let best = log
        .iter()
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .cloned()
        .expect("the start was evaluated");
    let baselines = baselines(spec, base, pool)?;
    Ok(Optimum {
        best,
        start: start_evaluation,
        baselines,
        evaluations: log.len(),
        iterations,
        stopped_because,
    })
}

/// Every run of the base scenario as it is, on the spec's seeds; each alone, so that one
/// failing run does not fail the others' seeds.
fn baselines(
    spec: &OptimizeSpec,
    base: &BaseScenario,
    pool: &rayon::ThreadPool,
) -> Result<Vec<Baseline>> {
    base.run_names()
        .into_iter()
        .map(|run| {
            let alone = base.only_run(&run)?;
            let column = column(&alone, &run, &spec.objective, "the objective")?;
            let objective = pool
                .install(|| seed_means(&alone, &[], spec.seeds, &[column]))
                .map(|means| means[0]);
            Ok(Baseline { run, objective })
        })
        .collect()
}

fn describe(parameters: &[Parameter], values: &[f64]) -> String {
    parameters
        .iter()
        .zip(values)
        .map(|(p, v)| format!("{} = {v}", p.key))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The base scenario with the best values set, as YAML with a header saying where it came from.
fn tuned_scenario(
    spec: &OptimizeSpec,
    spec_path: &Path,
    base: &BaseScenario,
    optimum: &Optimum,
) -> Result<String> {
    let numbers: Vec<Value> = optimum
        .best
        .values
        .iter()
        .map(|&v| Value::from(v))
        .collect();
    let point: Vec<(&str, &Value)> = spec
        .parameters
        .iter()
        .map(|p| p.key.as_str())
        .zip(&numbers)
        .collect();
    let tree = base.tree_with(&point)?;
    Ok(format!(
        "# {} tuned by wagon optimize {}: {}\n# minimising the mean {}.{} over {SEED_KEY} 1..{}: {}\n{}",
        base.origin,
        spec_path.display(),
        describe(&spec.parameters, &optimum.best.values),
        spec.run,
        spec.objective,
        spec.seeds,
        optimum.best.objective.map_or("-".to_owned(), |j| format!("{j}")),
        serde_yaml::to_string(&tree)?
    ))
}

/// Runs `wagon optimize`: what it prints on stdout.
pub fn run(args: &OptimizeArgs) -> Result<String> {
    let started = Instant::now();
    let text = std::fs::read_to_string(&args.spec)
        .map_err(|e| format!("cannot read optimize spec {}: {e}", args.spec.display()))?;
    let origin = args.spec.display().to_string();
    let base_name = serde_yaml::from_str::<Value>(&text)
        .ok()
        .and_then(|v| v.get("base").and_then(Value::as_str).map(str::to_owned));
    let spec_dir = args.spec.parent().unwrap_or(Path::new("."));
    // The model decides the default objective, so the base is read before the spec is checked.
    let base = match &base_name {
        Some(name) => Some(
            BaseScenario::load(name, spec_dir)
                .map_err(|e| format!("optimize spec {origin}: {e}"))?,
        ),
        None => None,
    };
    let default_objective = base.as_ref().map_or("", |b| b.comfort_figure());
    let spec = OptimizeSpec::parse(&text, &origin, default_objective)?;
    let base = base.expect("a parsed spec has a base");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.map_or(0, |j| j as usize))
        .build()?;
    let optimum =
        optimize(&spec, &base, &pool).map_err(|e| format!("optimize spec {origin}: {e}"))?;
    let tuned = tuned_scenario(&spec, &args.spec, &base, &optimum)?;
    std::fs::write(&args.out, tuned)
        .map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
    let elapsed = started.elapsed().as_secs_f64();
    let runs = optimum.evaluations as u64 * spec.seeds;
    if args.json {
        let evaluation = |e: &Evaluation| {
            json!({
                "values": spec.parameters.iter().zip(&e.values).map(|(p, v)| (p.key.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "objective": e.objective,
                "constraints": spec.constraints.iter().zip(&e.constraints).map(|(c, v)| (c.figure.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "cost": if e.cost.is_finite() { json!(e.cost) } else { json!(null) },
                "error": e.error,
            })
        };
        let value = json!({
            "spec": args.spec,
            "base": base.origin,
            "run": spec.run,
            "objective": format!("{}.{}", spec.run, spec.objective),
            "seeds": spec.seeds,
            "best": evaluation(&optimum.best),
            "start": evaluation(&optimum.start),
            "baselines": optimum.baselines.iter().map(|b| (b.run.clone(), match &b.objective {
                Ok(j) => json!(j),
                Err(e) => json!({"error": e}),
            })).collect::<serde_json::Map<_, _>>(),
            "evaluations": optimum.evaluations,
            "runs": runs,
            "iterations": optimum.iterations,
            "stopped_because": optimum.stopped_because,
            "wall_time_s": elapsed,
            "tuned_scenario": args.out,
        });
        return Ok(serde_json::to_string_pretty(&value)? + "\n");
    }
    let figure = |j: Option<f64>| j.map_or("failed".to_owned(), |j| format!("{j:.4}"));
    let mut out = format!(
        "wagon optimize: {} of {}, mean {}.{} over {SEED_KEY} 1..{}\n  best: {}\n  objective {} (start {}: {}), {} evaluations ({} runs, {} iterations, {}) in {:.1} s\n",
        spec.parameters.iter().map(|p| p.key.as_str()).collect::<Vec<_>>().join(", "),
        base.origin,
        spec.run,
        spec.objective,
        spec.seeds,
        describe(&spec.parameters, &optimum.best.values),
        figure(optimum.best.objective),
        describe(&spec.parameters, &optimum.start.values),
        figure(optimum.start.objective),
        optimum.evaluations,
        runs,
        optimum.iterations,
        optimum.stopped_because,
        elapsed,
    );
    for (c, mean) in spec.constraints.iter().zip(&optimum.best.constraints) {
        out += &format!("  {}: {} (max {})\n", c.figure, figure(*mean), c.max);
    }
    out += "  the base scenario's runs on the same seeds:\n";
    for b in &optimum.baselines {
        let value = match &b.objective {
            Ok(j) => format!("{j:.4}"),
            Err(e) => format!("failed: {e}"),
        };
        out += &format!("    {:<16} {value}\n", b.run);
    }
    out += &format!("  {}\n", args.out.display());
    Ok(out)
}
