//! RIHS01 type hashes (REP 2011), as rosbag2 writes them into `type_description_hash` and the
//! MCAP channel metadata `topic_type_hash`.
//!
//! A RIHS01 hash is `RIHS01_` + the hex SHA-256 of the canonical JSON of the type's
//! `type_description_interfaces/msg/TypeDescription` (the type and every type it references,
//! sorted by name; field default values left out; Python `json.dumps` separators `", "` and
//! `": "`), as `rosidl_generator_type_description` computes it at build time.
//!
//! * [`known_type_hash`] gives the hash of this project's message types from an embedded table.
//!   The values are copied from the `type_hashes` of the `share/<pkg>/msg/<Type>.json` files that
//!   the Kilted interface wheels install (`ros-kilted-{rosgraph,std,sensor,geometry,diagnostic}-msgs`
//!   5.5.1 / 2.3.0, from `requirements-test.txt`); a test checks them against those files when the
//!   venv is there.
//! * [`rihs01_from_ros2msg`] computes the hash of any message type from its complete `ros2msg`
//!   definition (what an MCAP schema holds), and [`rihs01_with_lookup`] from `.msg` texts looked
//!   up by name. A test checks it against every `.json` of the installed interface packages.
//!
//! Other types get the hash the caller passes (the recorder may learn it from discovery), or an
//! empty string, as rosbag2 writes when it does not know it.

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

/// RIHS01 hashes of the message types this project publishes (and `std_msgs/msg/String`, which the
/// rosbag2 fixtures and ROS 2 demos use), from the installed Kilted `.json` type descriptions.
const KNOWN_HASHES: &[(&str, &str)] = &[
    (
        "builtin_interfaces/msg/Time",
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
    ),
    (
        "rosgraph_msgs/msg/Clock",
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    (
        "std_msgs/msg/Header",
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    ),
    (
        "std_msgs/msg/String",
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    ),
    (
        "geometry_msgs/msg/Vector3",
        "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
    ),
    (
        "geometry_msgs/msg/Quaternion",
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
    ),
    (
        "geometry_msgs/msg/Wrench",
        "RIHS01_018e8519d57c16adbe97c9fe1460ef21fec7e31bc541de3d653a35895677ce52",
    ),
    (
        "geometry_msgs/msg/WrenchStamped",
        "RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77",
    ),
    (
        "sensor_msgs/msg/JointState",
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    ),
    (
        "sensor_msgs/msg/Imu",
        "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b",
    ),
    (
        "diagnostic_msgs/msg/KeyValue",
        "RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42",
    ),
    (
        "diagnostic_msgs/msg/DiagnosticStatus",
        "RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4",
    ),
    (
        "diagnostic_msgs/msg/DiagnosticArray",
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    ),
];

/// The RIHS01 hash of a type in the embedded table (`"sensor_msgs/msg/Imu"` or
/// `"sensor_msgs/Imu"`), `None` for other types.
pub fn known_type_hash(type_name: &str) -> Option<&'static str> {
    let full = full_type_name(type_name)?;
    KNOWN_HASHES
        .iter()
        .find(|(n, _)| *n == full)
        .map(|(_, h)| *h)
}

/// Every `(type name, RIHS01 hash)` of the embedded table.
pub fn known_type_hashes() -> &'static [(&'static str, &'static str)] {
    KNOWN_HASHES
}

/// `pkg/Name` or `pkg/msg/Name` → `pkg/msg/Name`.
fn full_type_name(type_name: &str) -> Option<String> {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, name] if !pkg.is_empty() && !name.is_empty() => Some(format!("{pkg}/msg/{name}")),
        [pkg, "msg", name] if !pkg.is_empty() && !name.is_empty() => {
            Some(format!("{pkg}/msg/{name}"))
        }
        _ => None,
    }
}

/// One field of a type description (`type_description_interfaces/msg/Field`, without the default).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldDescription {
    pub name: String,
    pub type_id: u8,
    pub capacity: u64,
    pub string_capacity: u64,
    /// `pkg/msg/Name` for a nested type, else empty.
    pub nested_type_name: String,
}

/// `type_description_interfaces/msg/IndividualTypeDescription`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndividualTypeDescription {
    /// `pkg/msg/Name`.
    pub type_name: String,
    pub fields: Vec<FieldDescription>,
}

/// `type_description_interfaces/msg/TypeDescription`: a type and every type it references.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeDescription {
    pub type_description: IndividualTypeDescription,
    pub referenced_type_descriptions: Vec<IndividualTypeDescription>,
}

fn json_string(s: &str) -> String {
    serde_json::to_string(s).expect("a string always serializes")
}

fn individual_json(t: &IndividualTypeDescription) -> String {
    let fields: Vec<String> = t
        .fields
        .iter()
        .map(|f| {
            format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                json_string(&f.name),
                f.type_id,
                f.capacity,
                f.string_capacity,
                json_string(&f.nested_type_name)
            )
        })
        .collect();
    format!(
        "{{\"type_name\": {}, \"fields\": [{}]}}",
        json_string(&t.type_name),
        fields.join(", ")
    )
}

impl TypeDescription {
    /// The canonical JSON REP 2011 hashes (referenced types sorted by name).
    pub fn canonical_json(&self) -> String {
        let mut refs: Vec<&IndividualTypeDescription> =
            self.referenced_type_descriptions.iter().collect();
        refs.sort_by(|a, b| a.type_name.cmp(&b.type_name));
        let refs: Vec<String> = refs.into_iter().map(individual_json).collect();
        format!(
            "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
            individual_json(&self.type_description),
            refs.join(", ")
        )
    }

    /// `RIHS01_<sha256 hex of the canonical JSON>`.
    pub fn rihs01(&self) -> String {
        let digest = Sha256::digest(self.canonical_json().as_bytes());
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        format!("RIHS01_{hex}")
    }

    /// Reads the `type_description_msg` object of a rosidl `.json` type description file.
    pub fn from_json(value: &serde_json::Value) -> Result<TypeDescription, String> {
        fn individual(v: &serde_json::Value) -> Result<IndividualTypeDescription, String> {
            let type_name = v["type_name"]
                .as_str()
                .ok_or("type description without type_name")?
                .to_string();
            let fields = v["fields"]
                .as_array()
                .ok_or_else(|| format!("{type_name}: no fields"))?
                .iter()
                .map(|f| {
                    let t = &f["type"];
                    Ok(FieldDescription {
                        name: f["name"].as_str().ok_or("field without name")?.to_string(),
                        type_id: t["type_id"].as_u64().ok_or("field without type_id")? as u8,
                        capacity: t["capacity"].as_u64().unwrap_or(0),
                        string_capacity: t["string_capacity"].as_u64().unwrap_or(0),
                        nested_type_name: t["nested_type_name"].as_str().unwrap_or("").to_string(),
                    })
                })
                .collect::<Result<Vec<_>, String>>()?;
            Ok(IndividualTypeDescription { type_name, fields })
        }
        Ok(TypeDescription {
            type_description: individual(&value["type_description"])?,
            referenced_type_descriptions: value["referenced_type_descriptions"]
                .as_array()
                .map(|refs| refs.iter().map(individual).collect())
                .transpose()?
                .unwrap_or_default(),
        })
    }
}

// `type_description_interfaces/msg/FieldType` ids.
const NESTED: u8 = 1;
const STRING: u8 = 17;
const WSTRING: u8 = 18;
const BOUNDED_STRING: u8 = 21;
const BOUNDED_WSTRING: u8 = 22;
const ARRAY: u8 = 48;
const BOUNDED_SEQUENCE: u8 = 96;
const UNBOUNDED_SEQUENCE: u8 = 144;

fn primitive_id(name: &str) -> Option<u8> {
    Some(match name {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        _ => return None,
    })
}

/// The fields of one `.msg` text (constants and comments skipped), nested names qualified with
/// `package` when they have none.
fn parse_msg_fields(
    type_name: &str,
    text: &str,
    package: &str,
) -> Result<Vec<FieldDescription>, String> {
    let mut fields = Vec::new();
    for raw in text.lines() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line
            .split_once(|c: char| c.is_whitespace())
            .ok_or_else(|| format!("{type_name}: cannot read line `{raw}`"))?;
        let rest = rest.trim_start();
        let name_end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let (name, after) = rest.split_at(name_end);
        if name.is_empty() {
            return Err(format!("{type_name}: no field name in `{raw}`"));
        }
        if after.trim_start().starts_with('=') {
            continue; // a constant
        }
        fields.push(field_type(type_name, ty, name, package)?);
    }
    if fields.is_empty() {
        // rosidl gives an empty message one dummy member.
        fields.push(FieldDescription {
            name: "structure_needs_at_least_one_member".to_string(),
            type_id: 3,
            capacity: 0,
            string_capacity: 0,
            nested_type_name: String::new(),
        });
    }
    Ok(fields)
}

fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

fn field_type(
    type_name: &str,
    ty: &str,
    name: &str,
    package: &str,
) -> Result<FieldDescription, String> {
    let bad = || format!("{type_name}: cannot read the type `{ty}` of `{name}`");
    let (base, array) = match ty.find('[') {
        Some(i) => (
            &ty[..i],
            Some(ty[i + 1..].strip_suffix(']').ok_or_else(bad)?),
        ),
        None => (ty, None),
    };
    let (offset, capacity) = match array {
        None => (0, 0),
        Some("") => (UNBOUNDED_SEQUENCE, 0),
        Some(n) => match n.strip_prefix("<=") {
            Some(b) => (BOUNDED_SEQUENCE, b.parse().map_err(|_| bad())?),
            None => (ARRAY, n.parse().map_err(|_| bad())?),
        },
    };
    let (type_id, string_capacity, nested) = if let Some(id) = primitive_id(base) {
        (id, 0, String::new())
    } else if base == "string" {
        (STRING, 0, String::new())
    } else if base == "wstring" {
        (WSTRING, 0, String::new())
    } else if let Some(b) = base.strip_prefix("string<=") {
        (BOUNDED_STRING, b.parse().map_err(|_| bad())?, String::new())
    } else if let Some(b) = base.strip_prefix("wstring<=") {
        (
            BOUNDED_WSTRING,
            b.parse().map_err(|_| bad())?,
            String::new(),
        )
    } else {
        let qualified = if base.contains('/') {
            base.to_string()
        } else {
            format!("{package}/{base}")
        };
        let nested = full_type_name(&qualified).ok_or_else(bad)?;
        (NESTED, 0, nested)
    };
    Ok(FieldDescription {
        name: name.to_string(),
        type_id: type_id + offset,
        capacity,
        string_capacity,
        nested_type_name: nested,
    })
}

/// The type description of `type_name`, with the `.msg` text of each type (`pkg/Name`) given by
/// `lookup`.
pub fn type_description_with_lookup(
    type_name: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
) -> Result<TypeDescription, String> {
    fn describe(
        full: &str,
        lookup: &dyn Fn(&str) -> Option<String>,
    ) -> Result<IndividualTypeDescription, String> {
        let mut parts = full.split('/');
        let (pkg, name) = match (parts.next(), parts.next(), parts.next()) {
            (Some(p), Some("msg"), Some(n)) => (p, n),
            _ => return Err(format!("bad type name {full}")),
        };
        let text = lookup(&format!("{pkg}/{name}"))
            .ok_or_else(|| format!("no definition of {pkg}/{name}"))?;
        Ok(IndividualTypeDescription {
            type_name: full.to_string(),
            fields: parse_msg_fields(full, &text, pkg)?,
        })
    }
    let full = full_type_name(type_name).ok_or_else(|| format!("bad type name {type_name}"))?;
    let main = describe(&full, lookup)?;
    let mut refs: BTreeMap<String, IndividualTypeDescription> = BTreeMap::new();
    let mut todo: Vec<String> = main
        .fields
        .iter()
        .filter(|f| !f.nested_type_name.is_empty())
        .map(|f| f.nested_type_name.clone())
        .collect();
    while let Some(t) = todo.pop() {
        if refs.contains_key(&t) || t == full {
            continue;
        }
        let d = describe(&t, lookup)?;
        todo.extend(
            d.fields
                .iter()
                .filter(|f| !f.nested_type_name.is_empty())
                .map(|f| f.nested_type_name.clone()),
        );
        refs.insert(t, d);
    }
    Ok(TypeDescription {
        type_description: main,
        referenced_type_descriptions: refs.into_values().collect(),
    })
}

/// The RIHS01 hash of `type_name` with `.msg` texts given by `lookup` (`pkg/Name` → text).
pub fn rihs01_with_lookup(
    type_name: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
) -> Result<String, String> {
    Ok(type_description_with_lookup(type_name, lookup)?.rihs01())
}

/// The `.msg` texts in a complete `ros2msg` definition: the main type's text first, then each
/// `MSG: pkg/Name` section after a line of `=`.
pub fn split_ros2msg(type_name: &str, definition: &str) -> BTreeMap<String, String> {
    let mut sections = BTreeMap::new();
    let main = full_type_name(type_name)
        .map(|f| f.replacen("/msg/", "/", 1))
        .unwrap_or_else(|| type_name.to_string());
    let mut current = main;
    let mut text = String::new();
    let mut lines = definition.lines().peekable();
    while let Some(line) = lines.next() {
        let is_sep = line.len() >= 3 && line.chars().all(|c| c == '=');
        if is_sep {
            if let Some(next) = lines.peek() {
                if let Some(dep) = next.strip_prefix("MSG: ") {
                    let dep = dep.trim().replacen("/msg/", "/", 1);
                    sections.insert(
                        std::mem::replace(&mut current, dep),
                        std::mem::take(&mut text),
                    );
                    lines.next();
                    continue;
                }
            }
        }
        text.push_str(line);
        text.push('\n');
    }
    sections.insert(current, text);
    sections
}

/// The RIHS01 hash of `type_name` from its complete `ros2msg` definition (the type's `.msg` text
/// and its dependencies in `MSG:` sections, as in an MCAP schema).
pub fn rihs01_from_ros2msg(type_name: &str, definition: &str) -> Result<String, String> {
    let sections = split_ros2msg(type_name, definition);
    rihs01_with_lookup(type_name, &|name: &str| sections.get(name).cloned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn share() -> Option<std::path::PathBuf> {
        let share = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/share");
        if share.is_dir() {
            Some(share)
        } else {
            eprintln!("skipped: no {} (make the test venv)", share.display());
            None
        }
    }

    #[test]
    fn computed_hashes_of_the_project_types_match_the_table() {
        for (name, hash) in KNOWN_HASHES {
            let def = if *name == "std_msgs/msg/String" {
                "string data\n".to_string()
            } else {
                wagon_msgs::msg::ros2msg_definition(name).unwrap()
            };
            assert_eq!(rihs01_from_ros2msg(name, &def).unwrap(), *hash, "{name}");
        }
        assert_eq!(
            known_type_hash("sensor_msgs/Imu"),
            known_type_hash("sensor_msgs/msg/Imu")
        );
        assert!(known_type_hash("test_msgs/msg/BasicTypes").is_none());
        assert!(known_type_hash("nonsense").is_none());
    }

    #[test]
    fn table_matches_installed_type_descriptions() {
        let Some(share) = share() else { return };
        for (name, hash) in KNOWN_HASHES {
            let mut parts = name.split('/');
            let (pkg, ty) = (parts.next().unwrap(), parts.nth(1).unwrap());
            let path = share.join(pkg).join("msg").join(format!("{ty}.json"));
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let json: serde_json::Value = serde_json::from_str(&text).unwrap();
            assert_eq!(json["type_hashes"][0]["type_name"], *name);
            assert_eq!(
                json["type_hashes"][0]["hash_string"],
                *hash,
                "{}",
                path.display()
            );
            // The canonical JSON of the installed description hashes to the same value.
            let desc = TypeDescription::from_json(&json["type_description_msg"]).unwrap();
            assert_eq!(desc.rihs01(), *hash);
        }
    }

    /// The computation from `.msg` texts agrees with rosidl for every message type installed in
    /// the venv (126 types of 12 packages in kilted).
    #[test]
    fn computed_hashes_match_every_installed_message() {
        let Some(share) = share() else { return };
        let lookup = |name: &str| {
            let (pkg, ty) = name.split_once('/')?;
            std::fs::read_to_string(share.join(pkg).join("msg").join(format!("{ty}.msg"))).ok()
        };
        let mut checked = 0;
        for pkg in std::fs::read_dir(&share).unwrap() {
            let msg_dir = pkg.unwrap().path().join("msg");
            let Ok(entries) = std::fs::read_dir(&msg_dir) else {
                continue;
            };
            for e in entries {
                let path = e.unwrap().path();
                if path.extension().and_then(|x| x.to_str()) != Some("json") {
                    continue;
                }
                let json: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
                let name = json["type_hashes"][0]["type_name"].as_str().unwrap();
                let want = json["type_hashes"][0]["hash_string"].as_str().unwrap();
                let got = rihs01_with_lookup(name, &lookup)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert_eq!(got, want, "{}", path.display());
                checked += 1;
            }
        }
        assert!(checked >= 13, "only {checked} type descriptions found");
    }

    #[test]
    fn msg_syntax() {
        let text = "# comment\nuint8 OK=0\nuint8 WARN = 1\nstring NAME=\"a#b\"\nfloat64[9] cov\nstring<=10 s \"x\" # default\nint32[<=3] b\nbyte[] raw\nchar c\nHeader header\n";
        let f = parse_msg_fields("p/msg/T", text, "std_msgs").unwrap();
        let ids: Vec<(u8, u64, u64, &str)> = f
            .iter()
            .map(|f| {
                (
                    f.type_id,
                    f.capacity,
                    f.string_capacity,
                    f.nested_type_name.as_str(),
                )
            })
            .collect();
        assert_eq!(
            ids,
            [
                (11 + 48, 9, 0, ""),
                (21, 0, 10, ""),
                (6 + 96, 3, 0, ""),
                (16 + 144, 0, 0, ""),
                (3, 0, 0, ""),
                (1, 0, 0, "std_msgs/msg/Header")
            ]
        );
        let sections = split_ros2msg(
            "geometry_msgs/msg/WrenchStamped",
            &wagon_msgs::msg::ros2msg_definition("geometry_msgs/msg/WrenchStamped").unwrap(),
        );
        assert_eq!(
            sections.keys().collect::<Vec<_>>(),
            [
                "builtin_interfaces/Time",
                "geometry_msgs/Vector3",
                "geometry_msgs/Wrench",
                "geometry_msgs/WrenchStamped",
                "std_msgs/Header"
            ]
        );
        assert!(rihs01_from_ros2msg("x/msg/Y", "Missing m\n").is_err());
    }
}
