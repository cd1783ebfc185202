//! Fuzzing of the configuration parsers (issue 6, item 5): scenario files
//! (`launch_scripts/scenarios/*.yaml`), the params files `wagon params` writes (as the nodes read
//! them: `--ros-args --params-file`, then typed against declarations) and `-p name:=value`
//! rules. The real files are mutated (characters changed, lines dropped, repeated or
//! re-indented, values replaced by hostile ones: NaN, infinities, huge and negative numbers,
//! wrong types, anchors, tags) and random YAML documents are generated. The properties: no
//! panic; either the text is accepted or the error names where it came from (the scenario or
//! params file) and, when a key is wrong, the key.
//!
//! A few hundred cases per property run in the normal test suite (`PROPTEST_CASES` overrides);
//! `tests/fuzz/run.sh SECONDS` runs each with fresh seeds until its time is up
//! (`WAGON_FUZZ_SECONDS`); a failure prints the seed, which `WAGON_FUZZ_SEED` replays.

use std::path::Path;

use launch_scripts::scenario::{AnyScenario, Scenario, ScenarioError, PAPER_YAML};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;
use wagon_fuzz::fuzz;
use wagon_ros::node::{resolve_params, ParamDecl};
use wagon_ros::{ParamsFile, RosArgs};

// ---------------------------------------------------------------------------------------------
// Mutations of YAML text
// ---------------------------------------------------------------------------------------------

/// Values a hostile or careless file holds.
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("".to_string()),
        Just("~".to_string()),
        Just(".nan".to_string()),
        Just(".inf".to_string()),
        Just("-.inf".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-320".to_string()),
        Just("18446744073709551616".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[1, 2, 3]".to_string()),
        Just("[.nan, 1]".to_string()),
        Just("[[1]]".to_string()),
        Just("{}".to_string()),
        Just("{a: 1}".to_string()),
        Just("[".to_string()),
        Just("\"unterminated".to_string()),
        Just("&a 1".to_string()),
        Just("*a".to_string()),
        Just("!!binary AAAA".to_string()),
        Just("!custom 3".to_string()),
        Just("physical".to_string()),
        Just("paper".to_string()),
        Just("passive".to_string()),
        Just("random".to_string()),
        Just("measured".to_string()),
        Just("classic_pid".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (0.0f64..1e6).prop_map(|v| v.to_string()),
        prop::collection::vec(any::<char>(), 0..10).prop_map(|c| c.into_iter().collect()),
    ]
}

#[derive(Debug, Clone)]
enum Edit {
    Char(Index, Index, char),
    DeleteChar(Index, Index),
    DropLine(Index),
    RepeatLine(Index),
    SwapLines(Index, Index),
    Indent(Index, bool),
    /// Replace the value after `key: ` on a line.
    Value(Index, String),
    /// Rename the key of a line (an unknown key, or a known one in the wrong place).
    Key(Index, String),
    /// Append a line (`key: value` at some indentation).
    Append(u8, String, String),
    Cut(Index),
}

fn key_name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("name".to_string()),
        Just("duration".to_string()),
        Just("physics_step".to_string()),
        Just("control_period".to_string()),
        Just("track".to_string()),
        Just("kind".to_string()),
        Just("runs".to_string()),
        Just("coupling".to_string()),
        Just("controller".to_string()),
        Just("gains".to_string()),
        Just("kp".to_string()),
        Just("tune".to_string()),
        Just("actuator".to_string()),
        Just("bandwidth_hz".to_string()),
        Just("speed".to_string()),
        Just("seed".to_string()),
        Just("psd".to_string()),
        Just("ros__parameters".to_string()),
        Just("/**".to_string()),
        Just("/wagon_plant".to_string()),
        Just("bogus_key".to_string()),
        "[a-z_]{1,12}".prop_map(|s| s),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<Index>(), any::<Index>(), any::<char>()).prop_map(|(l, c, x)| Edit::Char(l, c, x)),
        (any::<Index>(), any::<Index>()).prop_map(|(l, c)| Edit::DeleteChar(l, c)),
        any::<Index>().prop_map(Edit::DropLine),
        any::<Index>().prop_map(Edit::RepeatLine),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        (any::<Index>(), any::<bool>()).prop_map(|(l, more)| Edit::Indent(l, more)),
        (any::<Index>(), hostile_value()).prop_map(|(l, v)| Edit::Value(l, v)),
        (any::<Index>(), key_name()).prop_map(|(l, k)| Edit::Key(l, k)),
        (0u8..8, key_name(), hostile_value()).prop_map(|(i, k, v)| Edit::Append(i, k, v)),
        any::<Index>().prop_map(Edit::Cut),
    ]
}

fn char_boundary(s: &str, mut at: usize) -> usize {
    while !s.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply_edits(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cut = None;
    for e in edits {
        if let Edit::Append(indent, k, v) = e {
            lines.push(format!("{}{k}: {v}", " ".repeat(*indent as usize)));
            continue;
        }
        if let Edit::Cut(i) = e {
            cut = Some(*i);
            continue;
        }
        if lines.is_empty() {
            continue;
        }
        let n = lines.len();
        match e {
            Edit::Char(l, c, x) => {
                let line = &mut lines[l.index(n)];
                let at = char_boundary(line, c.index(line.len() + 1));
                line.insert(at, *x);
            }
            Edit::DeleteChar(l, c) => {
                let line = &mut lines[l.index(n)];
                if !line.is_empty() {
                    let at = char_boundary(line, c.index(line.len()));
                    line.remove(at);
                }
            }
            Edit::DropLine(l) => {
                lines.remove(l.index(n));
            }
            Edit::RepeatLine(l) => {
                let line = lines[l.index(n)].clone();
                lines.insert(l.index(n), line);
            }
            Edit::SwapLines(a, b) => lines.swap(a.index(n), b.index(n)),
            Edit::Indent(l, more) => {
                let line = &mut lines[l.index(n)];
                if *more {
                    line.insert_str(0, "  ");
                } else if line.starts_with("  ") {
                    line.drain(..2);
                }
            }
            Edit::Value(l, v) => {
                let line = &mut lines[l.index(n)];
                if let Some(colon) = line.find(": ") {
                    line.truncate(colon + 2);
                    line.push_str(v);
                } else if let Some(dash) = line.find("- ") {
                    line.truncate(dash + 2);
                    line.push_str(v);
                }
            }
            Edit::Key(l, k) => {
                let line = &mut lines[l.index(n)];
                if let Some(colon) = line.find(':') {
                    let indent = line.len() - line.trim_start().len();
                    let indent = indent + usize::from(line.trim_start().starts_with("- ")) * 2;
                    if indent <= colon {
                        line.replace_range(indent..colon, k);
                    }
                }
            }
            Edit::Append(..) | Edit::Cut(_) => unreachable!(),
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    if let Some(i) = cut {
        let at = char_boundary(&out, i.index(out.len() + 1));
        out.truncate(at);
    }
    out
}

/// A random YAML document: maps with scenario and params keys, lists and hostile scalars.
fn random_yaml() -> impl Strategy<Value = String> {
    let leaf = hostile_value().prop_map(|v| {
        serde_yaml::from_str::<serde_yaml::Value>(&v).unwrap_or(serde_yaml::Value::String(v))
    });
    let tree = leaf.prop_recursive(4, 40, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(serde_yaml::Value::Sequence),
            prop::collection::vec((key_name(), inner), 0..6).prop_map(|kv| {
                serde_yaml::Value::Mapping(
                    kv.into_iter()
                        .map(|(k, v)| (serde_yaml::Value::String(k), v))
                        .collect(),
                )
            }),
        ]
    });
    tree.prop_map(|v| serde_yaml::to_string(&v).unwrap_or_default())
}

// ---------------------------------------------------------------------------------------------
// Scenarios
// ---------------------------------------------------------------------------------------------

fn scenario_files() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    assert!(out.len() >= 2, "{out:?}");
    assert!(out.iter().any(|(_, t)| t == PAPER_YAML));
    out
}

/// Parses a scenario text; an error must name its origin, and an invalid key the key.
fn check_scenario(text: &str) -> Result<(), TestCaseError> {
    let origin = "fuzzed.yaml";
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    match AnyScenario::parse(text, origin, &base) {
        Ok(AnyScenario::Paper(s)) => {
            // What the commands do with a scenario before simulating it.
            let _ = s.clock();
            for run in &s.runs {
                let _ = s.model(run);
            }
        }
        Ok(AnyScenario::TwoBogie(s)) => {
            let track = s
                .build_track()
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            for run in &s.runs {
                s.closed_loop(run, track.clone())
                    .map_err(|e| TestCaseError::fail(format!("{}: {e}", run.name)))?;
            }
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.contains(origin), "no origin in {msg:?}");
            if let ScenarioError::Invalid { key, .. } = &e {
                prop_assert!(!key.is_empty(), "an empty key in {msg:?}");
            }
        }
    }
    Ok(())
}

#[test]
fn mutated_scenario_files_parse_or_name_the_key() {
    let files = scenario_files();
    let strategy = (any::<Index>(), prop::collection::vec(edit(), 1..5));
    fuzz("mutated scenarios", 150, strategy, |(f, edits)| {
        let (_, text) = &files[f.index(files.len())];
        check_scenario(&apply_edits(text, &edits))
    });
}

#[test]
fn random_yaml_as_a_scenario() {
    fuzz("random scenarios", 200, random_yaml(), |text| {
        check_scenario(&text)
    });
}

// ---------------------------------------------------------------------------------------------
// Params files and -p rules
// ---------------------------------------------------------------------------------------------

/// What `wagon params paper --run pid` prints.
fn paper_params() -> String {
    let s = Scenario::load("paper").unwrap();
    let run = s.runs.iter().find(|r| r.name == "pid").unwrap();
    launch_scripts::run::params_file(&s, run, 0, &Default::default()).unwrap()
}

const NODES: [&str; 3] = ["/wagon_plant", "/pid_controller", "/track_input"];

/// The declarations a node of `fqn` would have if it declared what the real file gives it (its
/// types and values as defaults): resolving a mutated file against them checks types and
/// finiteness as the nodes do.
fn declarations(file: &ParamsFile, fqn: &str) -> Vec<ParamDecl> {
    let mut seen = std::collections::BTreeSet::new();
    file.params_for(fqn)
        .into_iter()
        .filter(|(name, _)| seen.insert(name.clone()))
        .map(|(name, value)| ParamDecl::new(name, value, ""))
        .collect()
}

fn check_params_text(
    text: &str,
    dir: &Path,
    decls: &[(String, Vec<ParamDecl>)],
) -> Result<(), TestCaseError> {
    let source = "fuzzed_params.yaml";
    match ParamsFile::parse(text, source) {
        Ok(f) => {
            for fqn in NODES {
                let _ = f.params_for(fqn);
            }
        }
        Err(e) => prop_assert!(e.contains(source), "no file name in {e:?}"),
    }
    // As a node reads it: --ros-args --params-file PATH, then typed against its declarations.
    let path = dir.join(format!("params_{}.yaml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let shown = path.display().to_string();
    match RosArgs::parse(["node", "--ros-args", "--params-file", &shown]) {
        Ok(args) => {
            for (fqn, d) in decls {
                if let Err(e) = resolve_params(d, &args, fqn) {
                    let msg = e.to_string();
                    prop_assert!(msg.contains('\''), "no parameter named in {msg:?}");
                }
            }
        }
        Err(e) => prop_assert!(e.to_string().contains(&shown), "no file name in {e}"),
    }
    Ok(())
}

#[test]
fn mutated_params_files_parse_or_name_the_file() {
    let text = paper_params();
    let real = ParamsFile::parse(&text, "paper").unwrap();
    let decls: Vec<(String, Vec<ParamDecl>)> = NODES
        .iter()
        .map(|n| (n.to_string(), declarations(&real, n)))
        .collect();
    assert!(decls.iter().all(|(_, d)| !d.is_empty()), "{text}");
    // The real file resolves cleanly against them.
    let tmp = tempfile_dir();
    check_params_text(&text, tmp.path(), &decls).unwrap();
    let strategy = prop::collection::vec(edit(), 1..5);
    fuzz("mutated params files", 200, strategy, |edits| {
        check_params_text(&apply_edits(&text, &edits), tmp.path(), &decls)
    });
    fuzz("random params files", 100, random_yaml(), |t| {
        check_params_text(&t, tmp.path(), &decls)
    });
}

#[test]
fn random_parameter_rules_parse_or_say_which() {
    let rule = (
        prop_oneof![key_name(), Just("a.b".to_string()), Just("".to_string())],
        prop_oneof![
            Just(":=".to_string()),
            Just("=".to_string()),
            Just(":".to_string())
        ],
        prop_oneof![
            hostile_value(),
            Just("[1, 'a']".to_string()),
            Just("['a', \"b\"]".to_string()),
            Just("[1,]".to_string()),
            Just("[,]".to_string()),
            Just("'".to_string()),
            Just("0x1f".to_string()),
            Just("017".to_string()),
            Just("0x".to_string()),
            Just("0o".to_string()),
            Just("-0x8000000000000001".to_string()),
        ],
    );
    fuzz("-p rules", 300, rule, |(name, sep, value)| {
        let rule = format!("{name}{sep}{value}");
        match RosArgs::parse(["node", "--ros-args", "-p", &rule]) {
            Ok(args) => {
                let _ = args.param_overrides("/wagon_plant");
            }
            // The rule as written, or quoted ({:?}) when it has quotes or backslashes.
            Err(e) => prop_assert!(
                e.to_string().contains(&rule) || e.to_string().contains(&format!("{rule:?}")),
                "no rule in {e}"
            ),
        }
        Ok(())
    });
}

/// A scratch directory for the params files (in memory when /dev/shm is there).
fn tempfile_dir() -> TempDir {
    TempDir::new()
}

struct TempDir(std::path::PathBuf);

impl TempDir {
    fn new() -> TempDir {
        let base = if Path::new("/dev/shm").is_dir() {
            std::path::PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let dir = base.join(format!("wagon_fuzz_config_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
