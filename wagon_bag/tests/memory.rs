//! The writer's memory does not grow with the recording: it holds the open chunk's index and the
//! compressor, not the messages. Measured with a counting allocator (Rust heap; zstd's and lz4's C
//! allocations are not seen by it, so the process's peak RSS is checked too). One test in this
//! binary, so nothing else allocates meanwhile.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use wagon_bag::{BagWriter, Compression, WriterOptions, DEFAULT_CHUNK_SIZE};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// A counting allocator is the only way to measure the heap from inside the test.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static A: Counting = Counting;

fn peak_rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

#[test]
fn writer_memory_is_bounded_by_the_chunk() {
    let tmp = tempfile::tempdir().unwrap();
    // Messages made once: the recording is 64 MiB of the same 1 KiB payload, about 60000 messages.
    let payload = vec![7u8; 1024];
    let mut report = Vec::new();
    for (i, compression) in [Compression::None, Compression::Lz4, Compression::Zstd]
        .into_iter()
        .enumerate()
    {
        let dir = tmp.path().join(format!("mem{i}"));
        let mut w = BagWriter::create(
            &dir,
            WriterOptions {
                compression,
                flush_interval: None,
                ..WriterOptions::default()
            },
        )
        .unwrap();
        add_sample_topics(&mut w);
        let id = w.topic_id("/wagon/state").unwrap();
        let base = CURRENT.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let total: u64 = 64 * 1024 * 1024;
        let n = total / payload.len() as u64;
        for k in 0..n {
            w.write(id, log_time(k), publish_time(k), &payload).unwrap();
        }
        let peak = PEAK.load(Ordering::Relaxed) - base;
        w.finish().unwrap();
        report.push(format!(
            "{compression:?}: {n} messages, {} MiB written, Rust heap peak {} KiB over the start, process peak RSS {} KiB",
            total >> 20,
            peak >> 10,
            peak_rss_kib()
        ));
        // The open chunk's message index (16 B a message, ~750 messages of 1 KiB in 768 KiB,
        // in a Vec that doubles) plus the 64 KiB write buffer and the summary's chunk indexes
        // (~85 chunks): far below one chunk, and not growing with the 64 MiB written.
        assert!(
            peak < (DEFAULT_CHUNK_SIZE as usize) / 2,
            "{}",
            report.last().unwrap()
        );
    }
    eprintln!("{}", report.join("\n"));
    // zstd's window and tables are C allocations: the whole test process stays small.
    assert!(peak_rss_kib() < 96 * 1024, "{}", report.join("\n"));
}
