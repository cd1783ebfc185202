//! Opening a bag: its files, `metadata.yaml`, the scan of each file's records into topics, counts,
//! times and chunks, the checks of salvage and [`Bag::verify`].

use super::*;

impl Bag {
    /// Opens a bag directory or an `.mcap` file, refusing damaged files.
    pub fn open(path: impl AsRef<Path>) -> Result<Bag> {
        Bag::open_with(path, OpenOptions::default())
    }

    /// Opens a bag directory or an `.mcap` file.
    pub fn open_with(path: impl AsRef<Path>, options: OpenOptions) -> Result<Bag> {
        let path = path.as_ref().to_path_buf();
        let meta = std::fs::metadata(&path).map_err(io_err(&path))?;
        let (dir, metadata, file_paths) = if meta.is_dir() {
            let yaml = path.join("metadata.yaml");
            if yaml.is_file() {
                let text = std::fs::read_to_string(&yaml).map_err(io_err(&yaml))?;
                let m = BagMetadata::from_yaml(&text).map_err(|detail| BagError::Metadata {
                    path: yaml.clone(),
                    detail,
                })?;
                if m.storage_identifier != "mcap" {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!("storage `{}` (only mcap is read)", m.storage_identifier),
                    });
                }
                if m.compression_mode.eq_ignore_ascii_case("file") {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!(
                            "file compression ({}): decompress the files first",
                            m.compression_format
                        ),
                    });
                }
                if m.compression_mode.eq_ignore_ascii_case("message")
                    && m.compression_format != "zstd"
                {
                    return Err(BagError::Unsupported {
                        path: yaml,
                        detail: format!("message compression `{}`", m.compression_format),
                    });
                }
                let mut files = Vec::new();
                for rel in &m.relative_file_paths {
                    let direct = path.join(rel);
                    // Before version 4 the paths include the bag directory's name.
                    let by_name = Path::new(rel).file_name().map(|n| path.join(n));
                    let found = if direct.is_file() {
                        direct
                    } else if let Some(p) = by_name.filter(|p| p.is_file()) {
                        p
                    } else {
                        return Err(BagError::MissingFile {
                            metadata: yaml,
                            file: direct,
                        });
                    };
                    files.push(found);
                }
                (Some(path.clone()), Some(m), files)
            } else {
                let mut files: Vec<PathBuf> = std::fs::read_dir(&path)
                    .map_err(io_err(&path))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "mcap"))
                    .collect();
                files.sort();
                if files.is_empty() {
                    return Err(BagError::NoBag { path });
                }
                (Some(path.clone()), None, files)
            }
        } else {
            (None, None, vec![path.clone()])
        };

        let mut issues = Vec::new();
        let mut files = Vec::new();
        for p in &file_paths {
            let scan = mcapfile::scan(p)?;
            for problem in &scan.problems {
                if !options.salvage {
                    return Err(problem_error(&scan, problem));
                }
                let issue = Issue {
                    file: scan.path.clone(),
                    offset: problem.offset,
                    kind: match problem.kind {
                        ProblemKind::Truncated => IssueKind::Truncated,
                        ProblemKind::BadChunk => IssueKind::CorruptChunk,
                        ProblemKind::BadRecord => IssueKind::BadRecord,
                        ProblemKind::Unreadable => IssueKind::Unreadable,
                    },
                    detail: problem.detail.clone(),
                };
                log::warn!("{issue}");
                issues.push(issue);
            }
            if scan.profile != "ros2" && !scan.profile.is_empty() {
                log::warn!(
                    "{}: MCAP profile is `{}`, not ros2",
                    scan.path.display(),
                    scan.profile
                );
            }
            files.push(BagFile {
                scan,
                channel_topic: HashMap::new(),
                bad_blocks: BTreeSet::new(),
            });
        }

        // Read every chunk when damage is to be skipped, or when the file does not say what
        // it holds (no statistics, or channels only inside chunks).
        let mut deep: Vec<Option<Counts>> = Vec::new();
        for f in &mut files {
            let need = options.salvage
                || f.scan.statistics.is_none()
                || (f.scan.channels.is_empty() && !f.scan.blocks.is_empty());
            if !need {
                deep.push(None);
                continue;
            }
            let mut counts = Counts::default();
            let mut file = File::open(&f.scan.path).map_err(io_err(&f.scan.path))?;
            for b in &f.scan.blocks {
                match mcapfile::load_block(&mut file, b).map_err(io_err(&f.scan.path))? {
                    Ok(content) => {
                        for (id, s) in content.schemas {
                            f.scan.schemas.entry(id).or_insert(s);
                        }
                        for (id, c) in content.channels {
                            f.scan.channels.entry(id).or_insert(c);
                        }
                        for m in &content.messages {
                            *counts.per_channel.entry(m.channel_id).or_default() += 1;
                            counts.bounds = Some(match counts.bounds {
                                None => (m.log_time, m.log_time),
                                Some((a, z)) => (a.min(m.log_time), z.max(m.log_time)),
                            });
                        }
                    }
                    Err(detail) => {
                        if !options.salvage {
                            return Err(BagError::CorruptChunk {
                                path: f.scan.path.clone(),
                                offset: b.offset,
                                detail,
                            });
                        }
                        let issue = Issue {
                            file: f.scan.path.clone(),
                            offset: b.offset,
                            kind: IssueKind::CorruptChunk,
                            detail: format!("chunk at offset {}: {detail}; skipped", b.offset),
                        };
                        log::warn!("{issue}");
                        issues.push(issue);
                        f.bad_blocks.insert(b.offset);
                    }
                }
            }
            deep.push(Some(counts));
        }

        // Topics: from the channels, by name, across files.
        let mut topics: Vec<TopicInfo> = Vec::new();
        let mut by_name: HashMap<String, usize> = HashMap::new();
        if let Some(m) = &metadata {
            for t in &m.topics {
                by_name.insert(t.name.clone(), topics.len());
                topics.push(TopicInfo {
                    name: t.name.clone(),
                    type_name: t.type_name.clone(),
                    serialization_format: t.serialization_format.clone(),
                    offered_qos_profiles: t.offered_qos_profiles.clone(),
                    type_description_hash: t.type_description_hash.clone(),
                    message_count: t.message_count,
                    definition_encoding: String::new(),
                    definition: String::new(),
                });
            }
        }
        let from_metadata = topics.len();
        for f in &mut files {
            for (&id, ch) in &f.scan.channels {
                let schema = f.scan.schemas.get(&ch.schema_id);
                let i = *by_name.entry(ch.topic.clone()).or_insert_with(|| {
                    topics.push(topic_from_channel(ch, schema));
                    topics.len() - 1
                });
                let t = &mut topics[i];
                if t.definition.is_empty() {
                    if let Some(s) = schema {
                        t.definition_encoding = s.encoding.clone();
                        t.definition = String::from_utf8_lossy(&s.data).into_owned();
                    }
                }
                if t.offered_qos_profiles.is_empty() {
                    if let Some(q) = ch.metadata.get("offered_qos_profiles") {
                        t.offered_qos_profiles = q.clone();
                    }
                }
                if t.type_description_hash.is_empty() {
                    if let Some(h) = ch.metadata.get("topic_type_hash") {
                        t.type_description_hash = h.clone();
                    }
                }
                f.channel_topic.insert(id, i);
            }
        }
        let mut counted = vec![0u64; topics.len()];
        let mut bounds: Option<(u64, u64)> = None;
        let mut merge = |a: u64, z: u64| {
            bounds = Some(match bounds {
                None => (a, z),
                Some((x, y)) => (x.min(a), y.max(z)),
            })
        };
        for (f, d) in files.iter().zip(&deep) {
            let (per_channel, b) = match (d, &f.scan.statistics) {
                (Some(c), _) => (c.per_channel.clone(), c.bounds),
                (None, Some(st)) => (
                    st.channel_message_counts.clone(),
                    (st.message_count > 0).then_some((st.message_start_time, st.message_end_time)),
                ),
                (None, None) => unreachable!("files without statistics are read in full"),
            };
            for (id, n) in per_channel {
                if let Some(&i) = f.channel_topic.get(&id) {
                    counted[i] += n;
                }
            }
            if let Some((a, z)) = b {
                merge(a, z);
            }
        }
        let use_metadata_counts = metadata.is_some() && !options.salvage;
        for (i, t) in topics.iter_mut().enumerate() {
            if !(use_metadata_counts && i < from_metadata) {
                t.message_count = counted[i];
            }
        }
        let (start, end, message_count) = match &metadata {
            Some(m) if !options.salvage => (
                m.starting_time_ns,
                m.starting_time_ns.saturating_add(m.duration_ns),
                m.message_count,
            ),
            _ => {
                let (a, z) = bounds.unwrap_or((0, 0));
                (a, z, counted.iter().sum())
            }
        };
        let message_compression = metadata
            .as_ref()
            .is_some_and(|m| m.compression_mode.eq_ignore_ascii_case("message"));
        let topic_names = topics.iter().map(|t| Arc::from(t.name.as_str())).collect();
        Ok(Bag {
            path,
            dir,
            metadata,
            files,
            topics,
            topic_names,
            start,
            end,
            message_count,
            options,
            issues,
            message_compression,
        })
    }

    /// The path this bag was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The bag directory (`None` for a bare `.mcap` file).
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The MCAP files.
    pub fn files(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.scan.path.as_path()).collect()
    }

    /// The `metadata.yaml`, when the bag has one.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// The topics: those of `metadata.yaml` in its order, then any other channel of the files.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// A topic by name.
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.name == name)
    }

    /// Log time of the first message (ns).
    pub fn start_time(&self) -> u64 {
        self.start
    }

    /// Log time of the last message (ns).
    pub fn end_time(&self) -> u64 {
        self.end
    }

    /// `end_time - start_time` (ns).
    pub fn duration(&self) -> u64 {
        self.end - self.start
    }

    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// `storage_identifier` (`mcap`).
    pub fn storage_identifier(&self) -> &str {
        self.metadata
            .as_ref()
            .map(|m| m.storage_identifier.as_str())
            .unwrap_or("mcap")
    }

    /// `ros_distro` of `metadata.yaml`, empty when not known.
    pub fn ros_distro(&self) -> &str {
        self.metadata
            .as_ref()
            .map(|m| m.ros_distro.as_str())
            .unwrap_or("")
    }

    /// rosbag2's `compression_format` and `compression_mode` (empty when none).
    pub fn compression(&self) -> (&str, &str) {
        self.metadata
            .as_ref()
            .map(|m| (m.compression_format.as_str(), m.compression_mode.as_str()))
            .unwrap_or(("", ""))
    }

    /// The MCAP chunk compressions used (`""` for none), e.g. `["zstd"]`.
    pub fn chunk_compressions(&self) -> Vec<String> {
        let mut all = BTreeSet::new();
        for f in &self.files {
            all.extend(f.scan.chunk_compressions());
        }
        all.into_iter().collect()
    }

    /// The MCAP header's library string of each file.
    pub fn libraries(&self) -> Vec<&str> {
        self.files.iter().map(|f| f.scan.library.as_str()).collect()
    }

    /// Every chunk of every file, in file order.
    pub fn chunks(&self) -> Vec<ChunkInfo> {
        let mut out = Vec::new();
        for f in &self.files {
            for b in &f.scan.blocks {
                if let BlockKind::Chunk {
                    compression,
                    uncompressed_size,
                    data,
                    ..
                } = &b.kind
                {
                    out.push(ChunkInfo {
                        file: f.scan.path.clone(),
                        offset: b.offset,
                        length: data.end - b.offset,
                        data_offset: data.start,
                        data_length: data.end - data.start,
                        compression: compression.clone(),
                        uncompressed_size: *uncompressed_size,
                        start_time: b.start_time,
                        end_time: b.end_time,
                    });
                }
            }
        }
        out
    }

    /// Damage found and skipped (only with [`OpenOptions::salvage`]).
    pub fn issues(&self) -> &[Issue] {
        &self.issues
    }

    /// Bytes on disk, as `ros2 bag info` counts them: the files directly in the bag directory
    /// (`metadata.yaml` included), or the file.
    pub fn size_bytes(&self) -> u64 {
        match &self.dir {
            Some(d) => std::fs::read_dir(d)
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok()?.metadata().ok())
                        .filter(|m| m.is_file())
                        .map(|m| m.len())
                        .sum()
                })
                .unwrap_or(0),
            None => self.files.iter().map(|f| f.scan.file_len).sum(),
        }
    }

    /// Reads every chunk and checks it (decompression, CRC, records).
    pub fn verify(&self) -> Result<()> {
        for f in &self.files {
            let mut file = File::open(&f.scan.path).map_err(io_err(&f.scan.path))?;
            for b in &f.scan.blocks {
                if f.bad_blocks.contains(&b.offset) {
                    continue;
                }
                if let Err(detail) =
                    mcapfile::load_block(&mut file, b).map_err(io_err(&f.scan.path))?
                {
                    return Err(BagError::CorruptChunk {
                        path: f.scan.path.clone(),
                        offset: b.offset,
                        detail,
                    });
                }
            }
        }
        Ok(())
    }
}

fn topic_from_channel(ch: &ChannelDef, schema: Option<&mcapfile::SchemaDef>) -> TopicInfo {
    TopicInfo {
        name: ch.topic.clone(),
        type_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
        serialization_format: ch.message_encoding.clone(),
        offered_qos_profiles: ch
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default(),
        type_description_hash: ch
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
        message_count: 0,
        definition_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
        definition: schema
            .map(|s| String::from_utf8_lossy(&s.data).into_owned())
            .unwrap_or_default(),
    }
}

/// Deep-scan totals of one file.
#[derive(Default)]
struct Counts {
    per_channel: BTreeMap<u16, u64>,
    bounds: Option<(u64, u64)>,
}

fn problem_error(scan: &Scan, p: &mcapfile::Problem) -> BagError {
    let path = scan.path.clone();
    match p.kind {
        ProblemKind::Truncated => BagError::Truncated {
            path,
            detail: p.detail.clone(),
        },
        ProblemKind::BadChunk => BagError::CorruptChunk {
            path,
            offset: p.offset,
            detail: p.detail.clone(),
        },
        ProblemKind::BadRecord | ProblemKind::Unreadable => BagError::Malformed {
            path,
            detail: format!(
                "{} (open with OpenOptions {{ salvage: true, .. }} to read the rest)",
                p.detail
            ),
        },
    }
}
