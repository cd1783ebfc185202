//! Setting a dotted key (`track.psd.class`, `runs.pid.controller.gains.kp`) in a scenario's YAML
//! value tree, before the scenario's own parser reads it: the parser, not this module, decides
//! whether the key exists and the value fits.

use serde_yaml::Value;

/// Sets `key` to `value` in `tree`. A part names a key of a mapping (created when absent, so
/// that a defaulted key the file does not write, such as `wagon.secondary_damping`, can be set
/// and then judged by the parser), or an element of a list by its index or by its `name`
/// (`runs.pid`). The error says which part cannot be followed.
pub fn set(tree: &mut Value, key: &str, value: Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = tree;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        let path = parts[..depth].join(".");
        let here = if path.is_empty() {
            "the scenario".to_owned()
        } else {
            format!("`{path}`")
        };
        node = match node {
            Value::Mapping(map) => {
                if last {
                    map.insert(Value::from(*part), value);
                    return Ok(());
                }
                let child = Value::from(*part);
                if !map.contains_key(&child) {
                    map.insert(child.clone(), Value::Mapping(Default::default()));
                }
                map.get_mut(&child).expect("just inserted")
            }
            Value::Sequence(list) => {
                let names: Vec<String> = list
                    .iter()
                    .filter_map(|e| e.get("name").and_then(Value::as_str).map(str::to_owned))
                    .collect();
                let position = part
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < list.len())
                    .or_else(|| {
                        list.iter()
                            .position(|e| e.get("name").and_then(Value::as_str) == Some(part))
                    })
                    .ok_or_else(|| {
                        format!(
                            "{here} has no element `{part}`: give an index below {} or a name ({})",
                            list.len(),
                            names.join(", ")
                        )
                    })?;
                if last {
                    list[position] = value;
                    return Ok(());
                }
                &mut list[position]
            }
            other => {
                return Err(format!(
                    "{here} is {}, not a mapping: it has no key `{part}`",
                    kind(other)
                ))
            }
        };
    }
    Ok(())
}

/// The value at `key` in `tree`, followed as [`set`] does (a list element by index or `name`);
/// `None` where the file does not write it.
pub fn get<'a>(tree: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(tree, |node, part| match node {
        Value::Mapping(map) => map.get(part),
        Value::Sequence(list) => part
            .parse::<usize>()
            .ok()
            .and_then(|i| list.get(i))
            .or_else(|| {
                list.iter()
                    .find(|e| e.get("name").and_then(Value::as_str) == Some(part))
            }),
        _ => None,
    })
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a mapping",
        Value::Tagged(_) => "a tagged value",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> Value {
        serde_yaml::from_str(
            "track: {kind: random, seed: 1}\nruns:\n  - {name: passive}\n  - {name: pid, controller: {gains: {kp: 1}}}\n",
        )
        .unwrap()
    }

    #[test]
    fn sets_existing_new_and_listed_keys() {
        let mut t = tree();
        set(&mut t, "track.seed", Value::from(7)).unwrap();
        set(&mut t, "wagon.secondary_damping", Value::from(2.0)).unwrap();
        set(&mut t, "runs.pid.controller.gains.kp", Value::from(3)).unwrap();
        set(&mut t, "runs.0.coupling", Value::from("paper")).unwrap();
        assert_eq!(t["track"]["seed"], Value::from(7));
        assert_eq!(t["wagon"]["secondary_damping"], Value::from(2.0));
        assert_eq!(t["runs"][1]["controller"]["gains"]["kp"], Value::from(3));
        assert_eq!(t["runs"][0]["coupling"], Value::from("paper"));
        assert_eq!(
            get(&t, "runs.pid.controller.gains.kp"),
            Some(&Value::from(3))
        );
        assert_eq!(get(&t, "runs.1.name"), Some(&Value::from("pid")));
        assert_eq!(get(&t, "runs.lqg.controller"), None);
        assert_eq!(get(&t, "track.seed.x"), None);
    }

    #[test]
    fn refuses_paths_through_scalars_and_unknown_runs() {
        let mut t = tree();
        let e = set(&mut t, "track.kind.x", Value::from(1)).unwrap_err();
        assert!(e.contains("`track.kind` is a string"), "{e}");
        let e = set(&mut t, "runs.lqg.controller", Value::from(1)).unwrap_err();
        assert!(
            e.contains("no element `lqg`") && e.contains("passive, pid"),
            "{e}"
        );
    }
}
