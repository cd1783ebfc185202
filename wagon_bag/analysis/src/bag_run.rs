//! A bag opened as a wagon run ([`BagRun`]): its run information, control period and topics.

use super::*;

/// `pkg/Type` (older bags) as `pkg/msg/Type`.
pub(crate) fn full_type_name(t: &str) -> String {
    let parts: Vec<&str> = t.split('/').collect();
    match parts.as_slice() {
        [pkg, name] => format!("{pkg}/msg/{name}"),
        _ => t.to_owned(),
    }
}

/// A bag opened as a wagon run.
pub struct BagRun {
    path: PathBuf,
    bag: Bag,
    /// What the bag's metadata says about the run.
    pub info: RunInfo,
    /// Control period, ns (metadata, else the spacing of the first `/wagon/state` stamps).
    pub period_ns: u64,
    /// The wagon signals the bag has messages of.
    pub signals: Vec<Signal>,
}

impl std::fmt::Debug for BagRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagRun")
            .field("path", &self.path)
            .field("info", &self.info)
            .field("period_ns", &self.period_ns)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

impl BagRun {
    /// Opens `path` and checks that it holds a wagon run: `/wagon/state` and both accelerometers
    /// with messages of their types (the error lists what is missing and what the bag has).
    pub fn open(path: impl AsRef<Path>) -> Result<BagRun> {
        let path = path.as_ref().to_path_buf();
        let bag = Bag::open(&path)?;
        let mut missing = Vec::new();
        let mut missing_other = Vec::new();
        let mut wrong = Vec::new();
        let mut signals = Vec::new();
        for s in Signal::ALL {
            let t = s.topic();
            match bag.topic(t.name) {
                Some(have) if full_type_name(&have.type_name) != t.type_name => {
                    wrong.push(format!(
                        "{} has type {}, not {}",
                        t.name, have.type_name, t.type_name
                    ))
                }
                Some(have) if have.serialization_format != "cdr" => wrong.push(format!(
                    "{} is serialized as `{}`, not cdr",
                    t.name, have.serialization_format
                )),
                Some(have) if have.message_count > 0 => signals.push(s),
                _ if s.needed_for_figures() => missing.push(t),
                _ => missing_other.push(t),
            }
        }
        if !wrong.is_empty() || !missing.is_empty() {
            let list = |v: &[TopicInfo]| {
                v.iter()
                    .map(|t| format!("{} ({})", t.name, t.type_name))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut parts = Vec::new();
            if !missing.is_empty() {
                parts.push(format!(
                    "no messages of {}, which the figures need",
                    list(&missing)
                ));
            }
            parts.extend(wrong);
            if !missing_other.is_empty() {
                parts.push(format!("also absent: {}", list(&missing_other)));
            }
            let has: Vec<String> = bag
                .topics()
                .iter()
                .map(|t| {
                    format!(
                        "{} ({}, {} message(s))",
                        t.name, t.type_name, t.message_count
                    )
                })
                .collect();
            let has = if has.is_empty() {
                "no topics".to_owned()
            } else {
                format!("topics {}", has.join(", "))
            };
            return Err(AnalyzeError::NotAWagonRun {
                detail: format!("{}; the bag has {has}", parts.join("; ")),
                missing: missing.iter().map(|t| t.name).collect(),
                path,
            });
        }
        let fallback = run_name_of_path(&path);
        let invalid = |detail: String| AnalyzeError::Invalid {
            path: path.clone(),
            detail,
        };
        let info = match bag.metadata() {
            Some(m) => RunInfo::from_custom_data(&m.custom_data, &fallback).map_err(invalid)?,
            None => RunInfo::named(fallback),
        };
        let period_ns = match info.control_period {
            Some(p) => period_ns_of(p).map_err(|e| invalid(format!("metadata.yaml: {e}")))?,
            None => infer_period(&bag).map_err(invalid)?,
        };
        Ok(BagRun {
            path,
            bag,
            info,
            period_ns,
            signals,
        })
    }

    /// The bag.
    pub fn bag(&self) -> &Bag {
        &self.bag
    }

    /// The bag's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads every message of the wagon topics into a [`RunData`], writing the rows to `csv`
    /// (a file) if given.
    pub fn read(&self, csv: Option<&Path>) -> Result<RunData> {
        let csv = csv.map(|p| TraceCsv::create(p, &BODY_NAMES)).transpose()?;
        let full = csv.is_some();
        let mut a = Assembler::new(
            self.info.clone(),
            &self.path,
            self.period_ns,
            &self.signals,
            csv,
        );
        let topics: BTreeSet<String> = self
            .signals
            .iter()
            .map(|s| s.topic().name.to_owned())
            .collect();
        // Decoding runs on the reader threads, the rows on this one.
        let bag = &self.bag;
        self.bag
            .messages_with(ReadOptions {
                topics: Some(topics),
                ..ReadOptions::default()
            })
            .for_each_mapped(
                |topic, data| {
                    let name = &bag.topics()[topic].name;
                    if full {
                        Decoded::new(name, data)
                    } else {
                        Decoded::for_figures(name, data)
                    }
                },
                |_, decoded| a.push_decoded(decoded),
            )?;
        a.finish()
    }
}

/// The name of a run whose bag has no metadata: the bag's file or directory name, or for
/// `runs/x/pid/bag` (as `wagon run` lays bags out) its parent's, `pid`.
pub(crate) fn run_name_of_path(path: &Path) -> String {
    let fallback = path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "bag".to_owned());
    // `runs/x/pid/bag` is `pid`'s bag: name it after the parent when the directory is `bag`.
    if fallback == "bag" {
        path.canonicalize()
            .ok()
            .and_then(|p| {
                p.parent()
                    .and_then(|q| q.file_name())
                    .map(|n| n.to_string_lossy().into_owned())
            })
            .unwrap_or(fallback)
    } else {
        fallback
    }
}

/// The control period of a bag without metadata: the spacing of its first two `/wagon/state`
/// stamps.
pub(crate) fn infer_period(bag: &Bag) -> std::result::Result<u64, String> {
    let mut stamps = Vec::new();
    for m in bag.messages_with(ReadOptions {
        topics: Some(BTreeSet::from([topics::WAGON_STATE.name.to_owned()])),
        ..ReadOptions::default()
    }) {
        let m = m.map_err(|e| e.to_string())?;
        if let Ok((stamp, _)) = decode(Signal::State, &m.data) {
            if stamps.last().is_none_or(|&l| l != stamp) {
                stamps.push(stamp);
            }
        }
        if stamps.len() == 2 {
            break;
        }
    }
    match stamps.as_slice() {
        [a, b] if b > a => Ok(b - a),
        _ => Err(format!(
            "cannot tell the control period: the metadata has no `{}` and {} has fewer than two \
             increasing stamps",
            keys::CONTROL_PERIOD,
            topics::WAGON_STATE.name
        )),
    }
}
