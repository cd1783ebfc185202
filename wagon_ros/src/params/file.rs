//! rcl params files ([`ParamsFile`]): node sections matched by node-name patterns, flattened
//! to `name: value` pairs.

use std::path::Path;

use serde_yaml::Value;

use super::scalar::{array_from_scalars, scalar_value, Scalar};
use super::value::ParamValue;

/// One node section of a params file: the node-name pattern (`/**`, `/ns/node`, `node`, ...)
/// and its parameters, in file order, nested keys joined with `.`.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeParams {
    pub pattern: String,
    pub params: Vec<(String, ParamValue)>,
}

/// A parsed params file (rcl YAML format: `node_name: ros__parameters: {...}`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsFile {
    /// Where it came from, for messages.
    pub source: String,
    pub nodes: Vec<NodeParams>,
}

const PARAMS_KEY: &str = "ros__parameters";

impl ParamsFile {
    /// Reads and parses a params file.
    pub fn load(path: &Path) -> Result<ParamsFile, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("params file {}: {e}", path.display()))?;
        ParamsFile::parse(&text, &path.display().to_string())
    }

    /// Parses params-file text; `source` names it in error messages.
    ///
    /// Typing follows YAML as serde_yaml reads it: plain `true`/`false`, integers, floats,
    /// everything else (including quoted text) strings. Unlike rcl (YAML 1.1 words), plain
    /// `yes`/`no`/`on`/`off` are strings here; write `true`/`false`.
    pub fn parse(text: &str, source: &str) -> Result<ParamsFile, String> {
        let doc: Value =
            serde_yaml::from_str(text).map_err(|e| format!("params file {source}: {e}"))?;
        let mut nodes = Vec::new();
        match doc {
            Value::Null => {}
            Value::Mapping(m) => walk_node_level(&m, "", source, &mut nodes)?,
            _ => {
                return Err(format!(
                    "params file {source}: expected a map of node names at the top level"
                ))
            }
        }
        Ok(ParamsFile {
            source: source.to_string(),
            nodes,
        })
    }

    /// The parameters that apply to node `fqn` (e.g. `/wagon_plant`), in file order (so later
    /// entries override earlier ones).
    pub fn params_for(&self, fqn: &str) -> Vec<(String, ParamValue)> {
        self.nodes
            .iter()
            .filter(|n| node_pattern_matches(&n.pattern, fqn))
            .flat_map(|n| n.params.iter().cloned())
            .collect()
    }
}

fn key_text(key: &Value, source: &str, at: &str) -> Result<String, String> {
    match key {
        Value::String(s) => Ok(s.clone()),
        Value::Bool(b) => Ok(b.to_string()),
        Value::Number(n) => Ok(n.to_string()),
        _ => Err(format!(
            "params file {source}: key under {at:?} must be a name"
        )),
    }
}

fn walk_node_level(
    map: &serde_yaml::Mapping,
    prefix: &str,
    source: &str,
    out: &mut Vec<NodeParams>,
) -> Result<(), String> {
    for (k, v) in map {
        let key = key_text(k, source, if prefix.is_empty() { "/" } else { prefix })?;
        if key == PARAMS_KEY {
            if prefix.is_empty() {
                return Err(format!(
                    "params file {source}: '{PARAMS_KEY}' needs a node name above it (e.g. '/**:')"
                ));
            }
            let mut params = Vec::new();
            match v {
                Value::Mapping(pm) => walk_params(pm, "", prefix, source, &mut params)?,
                Value::Null => {}
                _ => {
                    return Err(format!(
                        "params file {source}: '{prefix}: {PARAMS_KEY}' must be a map of parameters"
                    ))
                }
            }
            validate_pattern(prefix).map_err(|e| format!("params file {source}: {e}"))?;
            out.push(NodeParams {
                pattern: prefix.to_string(),
                params,
            });
        } else {
            let name = if prefix.is_empty() {
                key.clone()
            } else {
                format!(
                    "{}/{}",
                    prefix.trim_end_matches('/'),
                    key.trim_start_matches('/')
                )
            };
            match v {
                Value::Mapping(m) => walk_node_level(m, &name, source, out)?,
                _ => {
                    return Err(format!(
                        "params file {source}: '{name}' must be a map containing '{PARAMS_KEY}'"
                    ))
                }
            }
        }
    }
    Ok(())
}

fn walk_params(
    map: &serde_yaml::Mapping,
    prefix: &str,
    node: &str,
    source: &str,
    out: &mut Vec<(String, ParamValue)>,
) -> Result<(), String> {
    for (k, v) in map {
        let key = key_text(k, source, node)?;
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        let at = || format!("params file {source}, node {node}, parameter '{name}'");
        match v {
            Value::Mapping(m) => walk_params(m, &name, node, source, out)?,
            Value::Sequence(items) => {
                let scalars = items
                    .iter()
                    .map(yaml_scalar)
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| format!("{}: {e}", at()))?;
                let value = array_from_scalars(scalars).map_err(|e| format!("{}: {e}", at()))?;
                out.push((name, value));
            }
            other => {
                let s = yaml_scalar(other).map_err(|e| format!("{}: {e}", at()))?;
                out.push((name, scalar_value(s)));
            }
        }
    }
    Ok(())
}

fn yaml_scalar(v: &Value) -> Result<Scalar, String> {
    match v {
        Value::Bool(b) => Ok(Scalar::Bool(*b)),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                Ok(Scalar::Integer(i))
            } else if n.is_u64() {
                Err(format!("integer {n} does not fit in 64 bits"))
            } else {
                Ok(Scalar::Double(n.as_f64().unwrap_or(f64::NAN)))
            }
        }
        Value::String(s) => Ok(Scalar::String(s.clone())),
        Value::Null => Err("has no value".to_string()),
        Value::Sequence(_) => Err("nested arrays are not parameter values".to_string()),
        Value::Mapping(_) => Err("a map inside an array is not a parameter value".to_string()),
        Value::Tagged(t) => yaml_scalar(&t.value),
    }
}

/// Checks a node-name pattern of a params file: `/**`, `/ns/node`, `node`, `/**/node`, `/ns/*`.
fn validate_pattern(pattern: &str) -> Result<(), String> {
    let body = pattern.strip_prefix('/').unwrap_or(pattern);
    if body.is_empty() {
        return Err(format!("node name {pattern:?} is empty"));
    }
    for seg in body.split('/') {
        let ok = !seg.is_empty()
            && (seg == "**"
                || seg
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '*'));
        if !ok {
            return Err(format!(
                "node name {pattern:?} is not a valid node name or pattern"
            ));
        }
    }
    Ok(())
}

/// Whether a params-file node pattern applies to the node with fully qualified name `fqn`.
///
/// As rcl/rclcpp: a pattern without a leading `/` is taken from the root (`wagon_plant` is
/// `/wagon_plant`); `*` matches within one name segment, `**` any number of segments
/// (`/**` matches every node).
pub fn node_pattern_matches(pattern: &str, fqn: &str) -> bool {
    fn seg_match(p: &[u8], s: &[u8]) -> bool {
        match (p.first(), s.first()) {
            (None, None) => true,
            (Some(b'*'), _) => seg_match(&p[1..], s) || (!s.is_empty() && seg_match(p, &s[1..])),
            (Some(a), Some(b)) if a == b => seg_match(&p[1..], &s[1..]),
            _ => false,
        }
    }
    fn path_match(p: &[&str], s: &[&str]) -> bool {
        match p.first() {
            None => s.is_empty(),
            Some(&"**") => (0..=s.len()).any(|k| path_match(&p[1..], &s[k..])),
            Some(seg) => {
                !s.is_empty()
                    && seg_match(seg.as_bytes(), s[0].as_bytes())
                    && path_match(&p[1..], &s[1..])
            }
        }
    }
    let p: Vec<&str> = pattern.trim_start_matches('/').split('/').collect();
    let s: Vec<&str> = fqn.trim_start_matches('/').split('/').collect();
    path_match(&p, &s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_file_flattens_and_matches_nodes() {
        let text = r#"
/**:
  ros__parameters:
    use_sim_time: true
    step: 0.001
wagon_plant:
  ros__parameters:
    coupling: paper
    masses:
      coach: 32000.0
      bogie: 2615.0
    wheels: [wheel_11, wheel_12]
    steps: [0, 5, 10]
/sim:
  pid_controller:
    ros__parameters:
      kp: 269.4
      label: '1'
"#;
        let f = ParamsFile::parse(text, "test.yaml").unwrap();
        assert_eq!(f.nodes.len(), 3);
        assert_eq!(f.nodes[2].pattern, "/sim/pid_controller");
        let plant = f.params_for("/wagon_plant");
        assert_eq!(
            plant,
            vec![
                ("use_sim_time".to_string(), ParamValue::Bool(true)),
                ("step".to_string(), ParamValue::Double(0.001)),
                ("coupling".to_string(), ParamValue::String("paper".into())),
                ("masses.coach".to_string(), ParamValue::Double(32000.0)),
                ("masses.bogie".to_string(), ParamValue::Double(2615.0)),
                (
                    "wheels".to_string(),
                    ParamValue::StringArray(vec!["wheel_11".into(), "wheel_12".into()])
                ),
                (
                    "steps".to_string(),
                    ParamValue::IntegerArray(vec![0, 5, 10])
                ),
            ]
        );
        // Namespaced node: only the wildcard matches the root-namespace name.
        assert_eq!(f.params_for("/pid_controller").len(), 2);
        let pid = f.params_for("/sim/pid_controller");
        assert_eq!(pid[2], ("kp".to_string(), ParamValue::Double(269.4)));
        assert_eq!(
            pid[3],
            ("label".to_string(), ParamValue::String("1".into()))
        );
        // The plant entry applies to the root-namespace plant only.
        assert_eq!(f.params_for("/sim/wagon_plant").len(), 2);
    }

    #[test]
    fn params_file_errors_name_file_node_and_key() {
        let e = ParamsFile::parse("/**:\n  ros__parameters:\n    gains: [1, 2.5]\n", "g.yaml")
            .unwrap_err();
        assert!(
            e.contains("g.yaml") && e.contains("/**") && e.contains("'gains'"),
            "{e}"
        );
        let e = ParamsFile::parse("/**:\n  ros__parameters:\n    kp:\n", "k.yaml").unwrap_err();
        assert!(
            e.contains("k.yaml") && e.contains("'kp'") && e.contains("no value"),
            "{e}"
        );
        let e = ParamsFile::parse("ros__parameters:\n  a: 1\n", "n.yaml").unwrap_err();
        assert!(e.contains("n.yaml") && e.contains("node name"), "{e}");
        let e = ParamsFile::parse("node:\n  a: 1\n", "m.yaml").unwrap_err();
        assert!(e.contains("m.yaml") && e.contains("'node/a'"), "{e}");
        let e = ParamsFile::parse("a: [1\n", "bad.yaml").unwrap_err();
        assert!(e.contains("bad.yaml"), "{e}");
        let e = ParamsFile::parse("/**:\n  ros__parameters:\n    e: []\n", "e.yaml").unwrap_err();
        assert!(e.contains("empty array"), "{e}");
        let e =
            ParamsFile::parse("bad-name:\n  ros__parameters:\n    a: 1\n", "b.yaml").unwrap_err();
        assert!(e.contains("bad-name"), "{e}");
        assert!(ParamsFile::load(Path::new("/nonexistent/p.yaml"))
            .unwrap_err()
            .contains("/nonexistent/p.yaml"));
        assert!(ParamsFile::parse("", "empty.yaml")
            .unwrap()
            .nodes
            .is_empty());
    }

    #[test]
    fn node_patterns() {
        assert!(node_pattern_matches("/**", "/wagon_plant"));
        assert!(node_pattern_matches("/**", "/a/b/c"));
        assert!(node_pattern_matches("**", "/x"));
        assert!(node_pattern_matches("wagon_plant", "/wagon_plant"));
        assert!(node_pattern_matches("/wagon_plant", "/wagon_plant"));
        assert!(!node_pattern_matches("wagon_plant", "/sim/wagon_plant"));
        assert!(node_pattern_matches("/**/wagon_plant", "/sim/wagon_plant"));
        assert!(node_pattern_matches("/**/wagon_plant", "/wagon_plant"));
        assert!(node_pattern_matches("/sim/*", "/sim/pid_controller"));
        assert!(!node_pattern_matches("/sim/*", "/sim/a/b"));
        assert!(node_pattern_matches("/sim/pid_*", "/sim/pid_controller"));
        assert!(!node_pattern_matches("/other/*", "/sim/pid_controller"));
    }
}
