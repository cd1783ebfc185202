//! `metadata.yaml`: `rosbag2_bagfile_information`, read in versions 1–9 and written in version 9.
//!
//! The keys, their order and their layout follow rosbag2's `rosbag2_storage/yaml.hpp` (the
//! yaml-cpp encoder of `BagMetadata`, version 9 = Jazzy/Kilted):
//! `version`, `storage_identifier`, `duration.nanoseconds`, `starting_time.nanoseconds_since_epoch`,
//! `message_count`, `topics_with_message_count` (each `topic_metadata` with `name`, `type`,
//! `serialization_format`, `offered_qos_profiles` — from version 9 a YAML list, before a YAML
//! string —, `type_description_hash` (version ≥ 7) and `message_count`), `compression_format`,
//! `compression_mode`, `relative_file_paths`, `files` (version ≥ 5: `path`, `starting_time`,
//! `duration`, `message_count`), `custom_data` (version ≥ 6, `~` when empty) and `ros_distro`
//! (version ≥ 8).

use std::collections::BTreeMap;

use serde_yaml::Value;

use crate::qos::{parse_qos_profiles, qos_from_value, qos_lines, Qos};

/// The metadata version this library writes.
pub const METADATA_VERSION: u32 = 9;
/// The ROS distribution written into `ros_distro`.
pub const ROS_DISTRO: &str = "kilted";

/// One topic of `topics_with_message_count`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicMetadata {
    pub name: String,
    /// `pkg/msg/Name` (old bags: `pkg/Name`).
    pub type_name: String,
    pub serialization_format: String,
    /// The offered QoS profiles as YAML text (the version 9 form for bags of version 9, the
    /// stored string for older bags). Read them with [`TopicMetadata::qos`].
    pub offered_qos_profiles: String,
    /// RIHS01 hash, or empty.
    pub type_description_hash: String,
    pub message_count: u64,
}

impl TopicMetadata {
    /// The offered QoS profiles, parsed.
    pub fn qos(&self) -> Result<Vec<Qos>, String> {
        parse_qos_profiles(&self.offered_qos_profiles)
    }
}

/// One entry of `files`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileInformation {
    pub path: String,
    pub starting_time_ns: u64,
    pub duration_ns: u64,
    pub message_count: u64,
}

/// `rosbag2_bagfile_information`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    pub duration_ns: u64,
    pub starting_time_ns: u64,
    pub message_count: u64,
    pub topics: Vec<TopicMetadata>,
    pub compression_format: String,
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    pub files: Vec<FileInformation>,
    pub custom_data: BTreeMap<String, String>,
    /// Empty when the bag does not say (versions < 8).
    pub ros_distro: String,
}

fn get<'a>(v: &'a Value, key: &str, path: &str) -> Result<&'a Value, String> {
    match v.get(key) {
        Some(x) if !x.is_null() => Ok(x),
        _ => Err(format!("missing {path}{key}")),
    }
}

fn get_u64(v: &Value, key: &str, path: &str) -> Result<u64, String> {
    let x = get(v, key, path)?;
    x.as_u64()
        .or_else(|| x.as_str().and_then(|s| s.parse().ok()))
        .ok_or_else(|| format!("{path}{key} is not a non-negative integer: {x:?}"))
}

fn get_str(v: &Value, key: &str, path: &str) -> Result<String, String> {
    match get(v, key, path)? {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.to_string()),
        Value::Bool(b) => Ok(b.to_string()),
        other => Err(format!("{path}{key} is not a string: {other:?}")),
    }
}

fn opt_str(v: &Value, key: &str, path: &str) -> Result<String, String> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(String::new()),
        Some(_) => get_str(v, key, path),
    }
}

fn nested_u64(v: &Value, key: &str, inner: &str, path: &str) -> Result<u64, String> {
    get_u64(get(v, key, path)?, inner, &format!("{path}{key}."))
}

impl BagMetadata {
    /// Reads the text of a `metadata.yaml` (rosbag2 versions 1–9; later versions are read as 9).
    pub fn from_yaml(text: &str) -> Result<BagMetadata, String> {
        let root: Value = serde_yaml::from_str(text).map_err(|e| format!("not YAML: {e}"))?;
        let p = "rosbag2_bagfile_information.";
        let m = root
            .get("rosbag2_bagfile_information")
            .ok_or("no rosbag2_bagfile_information (not a rosbag2 metadata file)")?;
        let version = get_u64(m, "version", p)? as u32;
        if version > METADATA_VERSION {
            log::warn!("metadata version {version} is newer than {METADATA_VERSION}; reading it as {METADATA_VERSION}");
        }
        let topics = match get(m, "topics_with_message_count", p)? {
            Value::Sequence(items) => items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let tp = format!("{p}topics_with_message_count[{i}].");
                    let t = get(item, "topic_metadata", &tp)?;
                    let tp = format!("{tp}topic_metadata.");
                    let qos = match t.get("offered_qos_profiles") {
                        None | Some(Value::Null) => String::new(),
                        Some(Value::String(s)) => s.clone(),
                        Some(list @ Value::Sequence(_)) => match qos_from_value(list) {
                            Ok(q) => crate::qos::qos_profiles_to_yaml(&q),
                            Err(_) => serde_yaml::to_string(list).unwrap_or_default(),
                        },
                        Some(other) => {
                            return Err(format!("{tp}offered_qos_profiles: unexpected {other:?}"))
                        }
                    };
                    Ok(TopicMetadata {
                        name: get_str(t, "name", &tp)?,
                        type_name: get_str(t, "type", &tp)?,
                        serialization_format: get_str(t, "serialization_format", &tp)?,
                        offered_qos_profiles: qos,
                        type_description_hash: opt_str(t, "type_description_hash", &tp)?,
                        message_count: get_u64(
                            item,
                            "message_count",
                            &format!("{p}topics_with_message_count[{i}]."),
                        )?,
                    })
                })
                .collect::<Result<Vec<_>, String>>()?,
            Value::Null => Vec::new(),
            other => {
                return Err(format!(
                    "{p}topics_with_message_count is not a list: {other:?}"
                ))
            }
        };
        let strings = |key: &str| -> Result<Vec<String>, String> {
            match m.get(key) {
                None | Some(Value::Null) => Ok(Vec::new()),
                Some(Value::Sequence(items)) => items
                    .iter()
                    .map(|x| {
                        x.as_str()
                            .map(str::to_string)
                            .ok_or_else(|| format!("{p}{key}: not a string: {x:?}"))
                    })
                    .collect(),
                Some(other) => Err(format!("{p}{key} is not a list: {other:?}")),
            }
        };
        let files = match m.get("files") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Sequence(items)) => items
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let fp = format!("{p}files[{i}].");
                    Ok(FileInformation {
                        path: get_str(f, "path", &fp)?,
                        starting_time_ns: nested_u64(
                            f,
                            "starting_time",
                            "nanoseconds_since_epoch",
                            &fp,
                        )?,
                        duration_ns: nested_u64(f, "duration", "nanoseconds", &fp)?,
                        message_count: get_u64(f, "message_count", &fp)?,
                    })
                })
                .collect::<Result<Vec<_>, String>>()?,
            Some(other) => return Err(format!("{p}files is not a list: {other:?}")),
        };
        let custom_data = match m.get("custom_data") {
            None | Some(Value::Null) => BTreeMap::new(),
            Some(Value::Mapping(map)) => map
                .iter()
                .map(|(k, v)| {
                    let s = |x: &Value| match x {
                        Value::String(s) => Some(s.clone()),
                        Value::Number(n) => Some(n.to_string()),
                        Value::Bool(b) => Some(b.to_string()),
                        _ => None,
                    };
                    match (s(k), s(v)) {
                        (Some(k), Some(v)) => Ok((k, v)),
                        _ => Err(format!("{p}custom_data: not a string pair: {k:?}: {v:?}")),
                    }
                })
                .collect::<Result<BTreeMap<_, _>, String>>()?,
            Some(other) => return Err(format!("{p}custom_data is not a map: {other:?}")),
        };
        Ok(BagMetadata {
            version,
            storage_identifier: get_str(m, "storage_identifier", p)?,
            duration_ns: nested_u64(m, "duration", "nanoseconds", p)?,
            starting_time_ns: nested_u64(m, "starting_time", "nanoseconds_since_epoch", p)?,
            message_count: get_u64(m, "message_count", p)?,
            topics,
            compression_format: opt_str(m, "compression_format", p)?,
            compression_mode: opt_str(m, "compression_mode", p)?,
            relative_file_paths: strings("relative_file_paths")?,
            files,
            custom_data,
            ros_distro: opt_str(m, "ros_distro", p)?,
        })
    }

    /// The `metadata.yaml` text, version 9, laid out as rosbag2 (yaml-cpp) writes it.
    pub fn to_yaml(&self) -> String {
        let mut o = Vec::new();
        o.push("rosbag2_bagfile_information:".to_string());
        o.push(format!("  version: {}", self.version));
        o.push(format!(
            "  storage_identifier: {}",
            scalar(&self.storage_identifier)
        ));
        o.push("  duration:".into());
        o.push(format!("    nanoseconds: {}", self.duration_ns));
        o.push("  starting_time:".into());
        o.push(format!(
            "    nanoseconds_since_epoch: {}",
            self.starting_time_ns
        ));
        o.push(format!("  message_count: {}", self.message_count));
        if self.topics.is_empty() {
            o.push("  topics_with_message_count: []".into());
        } else {
            o.push("  topics_with_message_count:".into());
            for t in &self.topics {
                o.push("    - topic_metadata:".into());
                o.push(format!("        name: {}", scalar(&t.name)));
                o.push(format!("        type: {}", scalar(&t.type_name)));
                o.push(format!(
                    "        serialization_format: {}",
                    scalar(&t.serialization_format)
                ));
                match t.qos() {
                    Ok(q) if q.is_empty() => o.push("        offered_qos_profiles: []".into()),
                    Ok(q) => {
                        o.push("        offered_qos_profiles:".into());
                        for profile in &q {
                            for (i, line) in qos_lines(profile).into_iter().enumerate() {
                                let lead = if i == 0 { "- " } else { "  " };
                                o.push(format!("          {lead}{line}"));
                            }
                        }
                    }
                    // Not readable as QoS: kept as the string it was.
                    Err(_) => o.push(format!(
                        "        offered_qos_profiles: {}",
                        scalar(&t.offered_qos_profiles)
                    )),
                }
                o.push(format!(
                    "        type_description_hash: {}",
                    scalar(&t.type_description_hash)
                ));
                o.push(format!("      message_count: {}", t.message_count));
            }
        }
        o.push(format!(
            "  compression_format: {}",
            scalar(&self.compression_format)
        ));
        o.push(format!(
            "  compression_mode: {}",
            scalar(&self.compression_mode)
        ));
        if self.relative_file_paths.is_empty() {
            o.push("  relative_file_paths: []".into());
        } else {
            o.push("  relative_file_paths:".into());
            for p in &self.relative_file_paths {
                o.push(format!("    - {}", scalar(p)));
            }
        }
        if self.files.is_empty() {
            o.push("  files: []".into());
        } else {
            o.push("  files:".into());
            for f in &self.files {
                o.push(format!("    - path: {}", scalar(&f.path)));
                o.push("      starting_time:".into());
                o.push(format!(
                    "        nanoseconds_since_epoch: {}",
                    f.starting_time_ns
                ));
                o.push("      duration:".into());
                o.push(format!("        nanoseconds: {}", f.duration_ns));
                o.push(format!("      message_count: {}", f.message_count));
            }
        }
        if self.custom_data.is_empty() {
            o.push("  custom_data: ~".into());
        } else {
            o.push("  custom_data:".into());
            for (k, v) in &self.custom_data {
                o.push(format!("    {}: {}", scalar(k), scalar(v)));
            }
        }
        o.push(format!("  ros_distro: {}", scalar(&self.ros_distro)));
        let mut text = o.join("\n");
        text.push('\n');
        text
    }
}

/// A YAML scalar as yaml-cpp emits it: plain when that reads back as the same string in YAML 1.1
/// and 1.2 readers, else double-quoted.
pub(crate) fn scalar(s: &str) -> String {
    const RESERVED: &[&str] = &[
        "y", "n", "yes", "no", "on", "off", "true", "false", "null", "~",
    ];
    let plain_chars = s
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '.' | '-'));
    let plain = !s.is_empty()
        && plain_chars
        && !s.starts_with(['-', '.'])
        && !RESERVED.contains(&s.to_ascii_lowercase().as_str())
        && s.parse::<f64>().is_err()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && matches!(serde_yaml::from_str::<Value>(s), Ok(Value::String(ref r)) if r == s);
    if plain {
        s.to_string()
    } else {
        double_quoted(s)
    }
}

/// `s` as a YAML double-quoted scalar. Everything YAML 1.1 does not allow in a document as it is
/// (C0 and C1 controls, DEL, the byte-order mark, U+FFFE/U+FFFF) or reads as a line break
/// (NEL, U+2028, U+2029) is escaped, so that any name a damaged or foreign bag holds (a topic
/// name with a DEL byte, say) reads back as the same string. JSON's escaping, used here before,
/// leaves DEL and the C1 controls raw, and a YAML reader then refuses the whole file.
fn double_quoted(s: &str) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            ' '..='~' => out.push(c),
            '\u{a0}'..='\u{d7ff}' | '\u{e000}'..='\u{fffd}' | '\u{10000}'..
                if !matches!(c, '\u{2028}' | '\u{2029}' | '\u{feff}') =>
            {
                out.push(c)
            }
            c if (c as u32) <= 0xff => write!(out, "\\x{:02X}", c as u32).expect("to a String"),
            c if (c as u32) <= 0xffff => write!(out, "\\u{:04X}", c as u32).expect("to a String"),
            c => write!(out, "\\U{:08X}", c as u32).expect("to a String"),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qos::qos_profiles_to_yaml;

    fn sample() -> BagMetadata {
        BagMetadata {
            version: 9,
            storage_identifier: "mcap".into(),
            duration_ns: 1_500_000_000,
            starting_time_ns: 1_000,
            message_count: 3,
            topics: vec![TopicMetadata {
                name: "/clock".into(),
                type_name: "rosgraph_msgs/msg/Clock".into(),
                serialization_format: "cdr".into(),
                offered_qos_profiles: qos_profiles_to_yaml(&[Qos::reliable_volatile(100)]),
                type_description_hash: "RIHS01_692f".into(),
                message_count: 3,
            }],
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec!["run_0.mcap".into()],
            files: vec![FileInformation {
                path: "run_0.mcap".into(),
                starting_time_ns: 1_000,
                duration_ns: 1_500_000_000,
                message_count: 3,
            }],
            custom_data: BTreeMap::new(),
            ros_distro: "kilted".into(),
        }
    }

    #[test]
    fn version_9_round_trip_and_layout() {
        let m = sample();
        let text = m.to_yaml();
        assert!(text.starts_with(
            "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  duration:\n    nanoseconds: 1500000000\n"
        ));
        assert!(text.contains(
            "        offered_qos_profiles:\n          - history: keep_last\n            depth: 100\n"
        ));
        assert!(text.contains("  compression_format: \"\"\n  compression_mode: \"\"\n"));
        assert!(text.ends_with("  custom_data: ~\n  ros_distro: kilted\n"));
        assert_eq!(BagMetadata::from_yaml(&text).unwrap(), m);

        let mut m2 = m.clone();
        m2.custom_data.insert("run".into(), "passive: yes".into());
        m2.custom_data.insert("gain".into(), "1.5".into());
        m2.topics.clear();
        let text = m2.to_yaml();
        assert!(text.contains("  custom_data:\n    gain: \"1.5\"\n    run: \"passive: yes\"\n"));
        assert!(text.contains("  topics_with_message_count: []\n"));
        assert_eq!(BagMetadata::from_yaml(&text).unwrap(), m2);
    }

    #[test]
    fn scalars() {
        assert_eq!(scalar("/wagon/state"), "/wagon/state");
        assert_eq!(scalar(""), "\"\"");
        assert_eq!(scalar("yes"), "\"yes\"");
        assert_eq!(scalar("12"), "\"12\"");
        assert_eq!(scalar("a: b"), "\"a: b\"");
        assert_eq!(scalar("RIHS01_ab12"), "RIHS01_ab12");
        assert_eq!(scalar("/a\u{7f}b"), "\"/a\\x7Fb\"");
        assert_eq!(scalar("say \"hi\"\\"), "\"say \\\"hi\\\"\\\\\"");
    }

    /// Every character, in every position of a string, reads back as itself: a recovered bag's
    /// metadata.yaml must open whatever bytes its topic names hold.
    #[test]
    fn every_character_reads_back() {
        let all: Vec<char> = (0..=0x10ffffu32).filter_map(char::from_u32).collect();
        for chunk in all.chunks(509) {
            let s: String = chunk.iter().collect();
            let text = format!("name: {}\n", scalar(&s));
            let v: Value =
                serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{:?}: {e}", &chunk[..4]));
            assert_eq!(v["name"].as_str(), Some(s.as_str()), "{:?}", &chunk[..4]);
        }
        for s in [
            "\u{7f}",
            "a\u{85}",
            "\u{feff}x",
            "\u{2028}",
            "\u{0}",
            "-",
            "",
            " x ",
            "#c",
        ] {
            let v: Value = serde_yaml::from_str(&format!("name: {}", scalar(s))).unwrap();
            assert_eq!(v["name"].as_str(), Some(s), "{s:?}");
        }
    }

    #[test]
    fn errors_name_the_key() {
        let e = BagMetadata::from_yaml("rosbag2_bagfile_information:\n  version: 9\n").unwrap_err();
        assert!(e.starts_with("missing rosbag2_bagfile_information."), "{e}");
        let e = BagMetadata::from_yaml("foo: 1").unwrap_err();
        assert!(e.contains("rosbag2_bagfile_information"), "{e}");
        assert!(BagMetadata::from_yaml(": [").is_err());
    }
}
