//! Reading the messages of a bag: [`Messages`], the chunks read ahead and merged in log-time
//! order.

use super::*;

impl Bag {
    /// Every message, in log-time order (ties in file order).
    pub fn messages(&self) -> Messages<'_> {
        self.messages_with(ReadOptions::default())
    }

    /// The messages `options` selects, in log-time order.
    pub fn messages_with(&self, options: ReadOptions) -> Messages<'_> {
        let mut order: Vec<(u64, usize, u64, usize)> = Vec::new();
        for (fi, f) in self.files.iter().enumerate() {
            for (bi, b) in f.scan.blocks.iter().enumerate() {
                if f.bad_blocks.contains(&b.offset) {
                    continue;
                }
                order.push((b.start_time, fi, b.offset, bi));
            }
        }
        order.sort_unstable();
        let topic_filter = options.topics.as_ref().map(|set| {
            self.topics
                .iter()
                .map(|t| set.contains(&t.name))
                .collect::<Vec<bool>>()
        });
        Messages {
            bag: self,
            files: self.files.iter().map(|_| None).collect(),
            blocks: order.into_iter().map(|(_, fi, _, bi)| (fi, bi)).collect(),
            next_block: 0,
            heap: BinaryHeap::new(),
            straight: VecDeque::new(),
            slots: Vec::new(),
            free: Vec::new(),
            topic_filter,
            start: options.start.unwrap_or(0),
            end: options.end.unwrap_or(u64::MAX),
            decompressed: Vec::new(),
            handed_out: None,
            prefetched: None,
        }
    }
}

struct Slot {
    content: ChunkContent,
    /// What [`Messages::for_each_mapped`]'s reader made of each message (a `Vec<Option<T>>`).
    mapped: Option<Box<dyn Any + Send>>,
    file: usize,
    remaining: usize,
}

/// A chunk read ahead: (file, block, its content, its messages mapped).
type Prefetched = (
    usize,
    usize,
    Result<ChunkContent>,
    Option<Box<dyn Any + Send>>,
);

/// A message borrowed from the chunk it is in (see [`Messages::for_each`]).
#[derive(Debug)]
pub struct MessageRef<'m> {
    pub topic: &'m Arc<str>,
    /// Index of the topic in [`Bag::topics`].
    pub topic_index: usize,
    /// Receive time (ns).
    pub log_time: u64,
    /// Send time (ns).
    pub publish_time: u64,
    pub sequence: u32,
    /// The serialized message (CDR with its encapsulation header).
    pub data: &'m [u8],
}

/// A pending message in [`Messages`]' merge heap (ordered by log time first).
type HeapEntry = (u64, u64, usize, usize, usize);

/// Iterator over messages in log-time order: a merge of the chunks by their start times.
///
/// Chunks that follow each other in time (what a recorder writes) are read straight through;
/// only messages of chunks that overlap in time go through the merge heap.
pub struct Messages<'a> {
    bag: &'a Bag,
    files: Vec<Option<File>>,
    /// (file, block) in the order of their start times.
    blocks: Vec<(usize, usize)>,
    next_block: usize,
    /// (log time, order, slot, message index, topic index).
    heap: BinaryHeap<Reverse<HeapEntry>>,
    /// Messages of a chunk in log-time order that no other loaded chunk overlaps:
    /// (slot, message index, topic index).
    straight: VecDeque<(usize, usize, usize)>,
    slots: Vec<Option<Slot>>,
    free: Vec<usize>,
    topic_filter: Option<Vec<bool>>,
    start: u64,
    end: u64,
    /// Buffer for a message decompressed on its own (rosbag2's per-message zstd).
    decompressed: Vec<u8>,
    /// (slot, message index, topic index) of the message handed out last, released at the next
    /// call (it borrows from it).
    handed_out: Option<(usize, usize, usize)>,
    /// Chunks read ahead by [`Messages::for_each`]'s reader thread, in the order `load` asks.
    prefetched: Option<Prefetcher>,
}

/// Threads of [`Messages::for_each_mapped`] that read, decompress and map chunks ahead.
const READERS: usize = 2;

/// The receiving ends of the reader threads, asked in turn.
struct Prefetcher {
    receivers: Vec<std::sync::mpsc::Receiver<Prefetched>>,
    next: usize,
}

impl Prefetcher {
    fn next_chunk(&mut self) -> Option<Prefetched> {
        let got = self.receivers[self.next % self.receivers.len()].recv().ok();
        self.next += 1;
        got
    }
}

/// Reads and decompresses block `bi` of file `fi`, opening the file in `files` if needed.
fn read_block(bag: &Bag, files: &mut [Option<File>], fi: usize, bi: usize) -> Result<ChunkContent> {
    let bag_file = &bag.files[fi];
    let block = &bag_file.scan.blocks[bi];
    let path = &bag_file.scan.path;
    if files[fi].is_none() {
        files[fi] = Some(File::open(path).map_err(io_err(path))?);
    }
    let file = files[fi].as_mut().expect("opened above");
    mcapfile::load_block(file, block)
        .map_err(io_err(path))?
        .map_err(|detail| BagError::CorruptChunk {
            path: path.clone(),
            offset: block.offset,
            detail,
        })
}

impl Messages<'_> {
    fn load(&mut self, fi: usize, bi: usize, order: u64) -> Result<()> {
        let bag_file = &self.bag.files[fi];
        let block = &bag_file.scan.blocks[bi];
        let path = &bag_file.scan.path;
        let (content, mapped) = match &mut self.prefetched {
            Some(p) => match p.next_chunk() {
                Some((f, b, content, mapped)) if (f, b) == (fi, bi) => (content?, mapped),
                _ => {
                    return Err(BagError::Usage(format!(
                        "{}: internal: the chunk reader went out of step",
                        path.display()
                    )))
                }
            },
            None => (read_block(self.bag, &mut self.files, fi, bi)?, None),
        };
        let slot = self.free.pop().unwrap_or_else(|| {
            self.slots.push(None);
            self.slots.len() - 1
        });
        let mut kept: Vec<(u64, usize, usize)> = Vec::with_capacity(content.messages.len());
        for (i, m) in content.messages.iter().enumerate() {
            let Some(&topic) = bag_file.channel_topic.get(&m.channel_id) else {
                log::warn!(
                    "{}: a message of unknown channel {} in the block at offset {} is skipped",
                    path.display(),
                    m.channel_id,
                    block.offset
                );
                continue;
            };
            if m.log_time < self.start || m.log_time >= self.end {
                continue;
            }
            if let Some(filter) = &self.topic_filter {
                if !filter[topic] {
                    continue;
                }
            }
            kept.push((m.log_time, i, topic));
        }
        let in_order = kept.windows(2).all(|w| w[0].0 <= w[1].0);
        let last_time = kept.last().map_or(0, |k| k.0);
        // No later block starts before this chunk's last message (blocks are sorted by start and
        // `next_block` is already past this one; a tie goes after this chunk, as in the merge).
        let alone = self.heap.is_empty()
            && self.straight.is_empty()
            && self
                .blocks
                .get(self.next_block)
                .is_none_or(|&(f, b)| self.bag.files[f].scan.blocks[b].start_time >= last_time);
        if in_order && alone {
            self.straight
                .extend(kept.iter().map(|&(_, i, topic)| (slot, i, topic)));
        } else {
            for &(t, i, topic) in &kept {
                self.heap
                    .push(Reverse((t, (order << 24) | i as u64, slot, i, topic)));
            }
        }
        if kept.is_empty() {
            self.free.push(slot);
        } else {
            self.slots[slot] = Some(Slot {
                content,
                mapped,
                file: fi,
                remaining: kept.len(),
            });
        }
        Ok(())
    }

    /// The next (slot, message index, topic index), loading blocks as needed.
    fn next_entry(&mut self) -> Option<Result<(usize, usize, usize)>> {
        if let Some(entry) = self.straight.pop_front() {
            return Some(Ok(entry));
        }
        while self.next_block < self.blocks.len() {
            let (fi, bi) = self.blocks[self.next_block];
            let block = &self.bag.files[fi].scan.blocks[bi];
            if let Some(Reverse((t, ..))) = self.heap.peek() {
                if block.start_time > *t {
                    break;
                }
            }
            let order = self.next_block as u64;
            self.next_block += 1;
            // (A chunk without messages, times 0..0, holds only definitions, which the open has
            // read: skipping it is right.)
            if !self.in_range(block) {
                continue;
            }
            if let Err(e) = self.load(fi, bi, order) {
                return Some(Err(e));
            }
            if let Some(entry) = self.straight.pop_front() {
                return Some(Ok(entry));
            }
        }
        let Reverse((_, _, slot, i, topic)) = self.heap.pop()?;
        Some(Ok((slot, i, topic)))
    }

    /// Marks message `slot`/`i` as handed out, freeing its chunk after the last one.
    fn release(&mut self, slot: usize) {
        let s = self.slots[slot]
            .as_mut()
            .expect("a slot with pending messages");
        s.remaining -= 1;
        if s.remaining == 0 {
            self.slots[slot] = None;
            self.free.push(slot);
        }
    }

    /// Moves to the next message (decompressing it if the bag compresses messages one by one);
    /// `None` at the end. [`Messages::current`] then borrows it.
    fn advance(&mut self) -> Option<Result<()>> {
        if let Some((slot, ..)) = self.handed_out.take() {
            self.release(slot);
        }
        let (slot, i, topic_index) = match self.next_entry()? {
            Ok(e) => e,
            Err(e) => return Some(Err(e)),
        };
        self.handed_out = Some((slot, i, topic_index));
        if self.bag.message_compression {
            let s = self.slots[slot]
                .as_ref()
                .expect("a slot with pending messages");
            let m = &s.content.messages[i];
            match zstd::stream::decode_all(&s.content.buf[m.data.clone()]) {
                Ok(d) => self.decompressed = d,
                Err(e) => {
                    return Some(Err(BagError::Malformed {
                        path: self.bag.files[s.file].scan.path.clone(),
                        detail: format!(
                            "a message of {} at {} ns does not decompress (zstd): {e}",
                            self.bag.topic_names[topic_index], m.log_time
                        ),
                    }))
                }
            }
        }
        Some(Ok(()))
    }

    /// The message [`Messages::advance`] moved to.
    fn current(&self) -> MessageRef<'_> {
        let (slot, i, topic_index) = self.handed_out.expect("advance() moved to a message");
        let s = self.slots[slot]
            .as_ref()
            .expect("a slot with pending messages");
        let m = &s.content.messages[i];
        MessageRef {
            topic: &self.bag.topic_names[topic_index],
            topic_index,
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            data: if self.bag.message_compression {
                &self.decompressed
            } else {
                &s.content.buf[m.data.clone()]
            },
        }
    }

    /// What the reader thread mapped the current message to.
    fn take_mapped<T: 'static>(&mut self) -> Option<T> {
        let (slot, i, _) = self.handed_out?;
        let mapped = self.slots[slot].as_mut()?.mapped.as_mut()?;
        mapped.downcast_mut::<Vec<Option<T>>>()?.get_mut(i)?.take()
    }

    /// The next message, borrowed from its chunk; `None` at the end.
    pub fn next_ref(&mut self) -> Option<Result<MessageRef<'_>>> {
        match self.advance()? {
            Ok(()) => Some(Ok(self.current())),
            Err(e) => Some(Err(e)),
        }
    }

    /// Whether `block` may hold messages of the time range.
    fn in_range(&self, block: &Block) -> bool {
        !(block.end_time < self.start || block.start_time >= self.end)
    }

    /// Calls `f` with every message in log-time order, borrowed (no copy of its data): the fast
    /// way through a large bag. Two threads read and decompress the chunks ahead (one each at
    /// most) while `f` runs.
    pub fn for_each<E: From<BagError>>(
        self,
        mut f: impl FnMut(MessageRef<'_>) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        self.for_each_mapped(|_, _| (), |m, ()| f(m))
    }

    /// As [`Messages::for_each`], with `map(topic_index, data)` applied to every message by the
    /// reader threads, chunk by chunk ahead of `f`, which gets each message with what `map` made
    /// of it: for decoding on the other cores.
    pub fn for_each_mapped<T: Send + 'static, E: From<BagError>>(
        mut self,
        map: impl Fn(usize, &[u8]) -> T + Sync,
        mut f: impl FnMut(MessageRef<'_>, T) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let bag = self.bag;
        let ahead: Vec<(usize, usize)> = self.blocks[self.next_block..]
            .iter()
            .copied()
            .filter(|&(fi, bi)| self.in_range(&bag.files[fi].scan.blocks[bi]))
            .collect();
        let (start, end) = (self.start, self.end);
        let filter = self.topic_filter.clone();
        let map = &map;
        std::thread::scope(|scope| {
            // Reader k takes every READERS-th chunk (k, k + READERS, …), so `load` receives the
            // chunks in order by asking the readers in turn.
            let mut receivers = Vec::with_capacity(READERS);
            for k in 0..READERS {
                let (tx, rx) = std::sync::mpsc::sync_channel::<Prefetched>(1);
                receivers.push(rx);
                let mine: Vec<(usize, usize)> =
                    ahead.iter().copied().skip(k).step_by(READERS).collect();
                let filter = &filter;
                scope.spawn(move || {
                    let mut files = (0..bag.files.len()).map(|_| None).collect::<Vec<_>>();
                    for (fi, bi) in mine {
                        let content = read_block(bag, &mut files, fi, bi);
                        let mapped = content.as_ref().ok().map(|c| {
                            let values: Vec<Option<T>> = c
                                .messages
                                .iter()
                                .map(|m| {
                                    let &topic = bag.files[fi].channel_topic.get(&m.channel_id)?;
                                    let wanted = m.log_time >= start
                                        && m.log_time < end
                                        && filter.as_ref().is_none_or(|f| f[topic]);
                                    let raw = &c.buf[m.data.clone()];
                                    match (wanted, bag.message_compression) {
                                        (false, _) => None,
                                        (true, false) => Some(map(topic, raw)),
                                        // Per-message zstd: `next_ref` reports a failure.
                                        (true, true) => zstd::stream::decode_all(raw)
                                            .ok()
                                            .map(|d| map(topic, &d)),
                                    }
                                })
                                .collect();
                            Box::new(values) as Box<dyn Any + Send>
                        });
                        let failed = content.is_err();
                        // The receiver is gone when `f` stopped early: nothing more to read.
                        if tx.send((fi, bi, content, mapped)).is_err() || failed {
                            break;
                        }
                    }
                });
            }
            self.prefetched = Some(Prefetcher { receivers, next: 0 });
            let mut visit = || loop {
                match self.advance() {
                    None => return Ok(()),
                    Some(Err(e)) => return Err(E::from(e)),
                    Some(Ok(())) => {}
                }
                let value = self.take_mapped::<T>();
                let m = self.current();
                match value {
                    Some(v) => f(m, v)?,
                    None => {
                        return Err(E::from(BagError::Usage(format!(
                            "a message of {} at {} ns was not read ahead",
                            m.topic, m.log_time
                        ))))
                    }
                }
            };
            let result = visit();
            // Drop the receiver before the scope joins the reader, which may wait to send.
            self.prefetched = None;
            result
        })
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage>;

    fn next(&mut self) -> Option<Result<BagMessage>> {
        Some(self.next_ref()?.map(|m| BagMessage {
            topic: m.topic.clone(),
            topic_index: m.topic_index,
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            data: m.data.to_vec(),
        }))
    }
}

impl Bag {
    /// Whether this bag was opened with [`OpenOptions::salvage`].
    pub fn salvaged(&self) -> bool {
        self.options.salvage
    }
}
