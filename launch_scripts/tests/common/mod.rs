//! Shared by the `wagon` integration tests: the network-namespace guard of the DDS tests, the
//! executables, scratch directories, trace CSVs, the check of a drawn figure.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Output;

/// Returns from the test (which passes) with a notice unless inside the private, loopback-only
/// network namespace of tests/run.sh (`wagon_ros::testing::in_private_netns`).
#[macro_export]
macro_rules! require_netns {
    () => {
        if !wagon_ros::testing::in_private_netns(concat!(file!(), ":", line!())) {
            return;
        }
    };
}

pub fn wagon() -> &'static str {
    env!("CARGO_BIN_EXE_wagon")
}

/// Where the node executables (and `wagon_bag`) of this build are.
pub fn bin_dir() -> PathBuf {
    Path::new(wagon()).parent().unwrap().to_owned()
}

/// A fresh, empty directory `name` under Cargo's scratch directory for integration tests.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// stdout of a command that must have succeeded.
pub fn check(out: Output, what: &str) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{what} failed: {}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// Rows of a trace CSV as strings (exact values), without the wheel accelerations, which are
/// not published over DDS.
pub fn rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("a_wheel"))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i].to_owned()).collect()
        })
        .collect()
}

/// Asserts that the trace CSV `got` holds the rows of `want` (as [`rows`] reads them) to the
/// character, `steps` rows; `what` names the run in a failure.
pub fn assert_same_rows(want: &Path, got: &Path, steps: usize, what: &str) {
    let (want, got) = (rows(want), rows(got));
    assert_eq!(want.len(), steps, "{what}: rows expected");
    assert_eq!(got.len(), want.len(), "{what}: rows");
    for (k, (x, y)) in want.iter().zip(&got).enumerate() {
        assert_eq!(x, y, "{what}: step {k} differs");
    }
}

/// A trace CSV as (header, rows of numbers).
pub fn columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The table part of `wagon simulate`/`run`/`analyze` output: from the header line with
/// `improvement` to the end of the table.
pub fn table(s: &str) -> String {
    s.lines()
        .skip_while(|l| !l.contains("improvement"))
        .take_while(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("\n")
}

/// A PNG of the figures' size, neither blank nor noise, with both runs' line colours on it.
pub fn assert_figure(path: &Path) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    assert_eq!(
        (info.width, info.height),
        (wagon_plot::WIDTH, wagon_plot::HEIGHT),
        "{}",
        path.display()
    );
    buf.truncate(info.buffer_size());
    let pixels: Vec<[u8; 3]> = buf.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let drawn = pixels.iter().filter(|p| **p != [255, 255, 255]).count();
    let fraction = drawn as f64 / pixels.len() as f64;
    assert!(
        (0.02..0.6).contains(&fraction),
        "{}: {:.1} % of the pixels drawn",
        path.display(),
        100.0 * fraction
    );
    let colours: std::collections::HashSet<_> = pixels.iter().collect();
    assert!(
        colours.len() > 20,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
    for colour in [[31, 119, 180], [214, 39, 40]] {
        let n = pixels.iter().filter(|p| **p == colour).count();
        assert!(n > 100, "{}: {n} pixels of {colour:?}", path.display());
    }
}
