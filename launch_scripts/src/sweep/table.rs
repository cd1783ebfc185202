//! `runs.csv`: one line per run, written as runs finish (any order) and flushed per line, so
//! that a killed sweep leaves at most a partial last line; reading it back for `--resume` and the
//! summary, one line at a time.
//!
//! Every field is kept on one line (line breaks in an error text become spaces), so a line is a
//! row and the first field, the run index, is never quoted.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// What a finished run's `status` field says.
pub const STATUS_OK: &str = "ok";

/// One field as CSV: quoted when it holds a comma or a quote, line breaks made spaces.
pub fn field(text: &str) -> String {
    let one_line = text.replace(['\r', '\n'], " ");
    if one_line.contains([',', '"']) {
        format!("\"{}\"", one_line.replace('"', "\"\""))
    } else {
        one_line
    }
}

/// A figure: round-trip exact (`{:?}`), empty when the run has none (a failed run, a run that
/// never settles, an EN 12299 figure of a run shorter than 5 s).
pub fn number(value: Option<f64>) -> String {
    value.map_or(String::new(), |v| format!("{v:?}"))
}

/// The fields of one CSV line (RFC 4180 quoting, one line).
pub fn split(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut current = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                current.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (false, '"') if current.is_empty() => quoted = true,
            (false, ',') => fields.push(std::mem::take(&mut current)),
            (_, c) => current.push(c),
        }
    }
    fields.push(current);
    fields
}

/// The runs already in a table: a flag per run index.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    pub done: Vec<bool>,
    pub count: usize,
    /// A partial last line (a run killed while its row was written) was dropped.
    pub dropped_partial_line: bool,
}

/// Reads which of the `run_count` runs the table `file` (at `path`, for errors) holds, checking
/// its header; a partial last line is not counted. Returns them and the length of the complete
/// lines (0 for an empty file). A complete line that is not a row of this sweep (bad index, wrong
/// field count, an index twice) is refused naming the line.
pub fn scan(
    file: &File,
    path: &Path,
    header: &str,
    run_count: usize,
) -> Result<(Finished, u64), String> {
    let annotate = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut finished = Finished {
        done: vec![false; run_count],
        count: 0,
        dropped_partial_line: false,
    };
    let columns = split(header).len();
    let mut reader = BufReader::new(file);
    let mut line = Vec::new();
    let mut complete_length = 0u64;
    let mut line_number = 0usize;
    loop {
        line.clear();
        let n = reader.read_until(b'\n', &mut line).map_err(annotate)?;
        if n == 0 {
            break;
        }
        if line.last() != Some(&b'\n') {
            finished.dropped_partial_line = true;
            break;
        }
        line_number += 1;
        let text = std::str::from_utf8(&line[..n - 1])
            .map_err(|_| format!("{} line {line_number}: not UTF-8", path.display()))?;
        if line_number == 1 {
            if text != header {
                return Err(format!(
                    "{} has other columns than this sweep writes (its first line is not this sweep's header)",
                    path.display()
                ));
            }
        } else {
            let at = |reason: String| format!("{} line {line_number}: {reason}", path.display());
            let fields = split(text);
            if fields.len() != columns {
                return Err(at(format!(
                    "{} fields, the header has {columns}",
                    fields.len()
                )));
            }
            let index: usize = fields[0]
                .parse()
                .ok()
                .filter(|&i| i < run_count)
                .ok_or_else(|| {
                    at(format!(
                        "`{}` is not a run index below {run_count}",
                        fields[0]
                    ))
                })?;
            if std::mem::replace(&mut finished.done[index], true) {
                return Err(at(format!("run {index} is in the table twice")));
            }
            finished.count += 1;
        }
        complete_length += n as u64;
    }
    Ok((finished, complete_length))
}

/// Opens `path` to append rows: creates it with `header` when absent or empty; otherwise checks
/// it ([`scan`]) and drops a partial last line.
pub fn open_for_append(
    path: &Path,
    header: &str,
    run_count: usize,
) -> Result<(File, Finished), String> {
    let annotate = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(annotate)?;
    let (finished, complete_length) = scan(&file, path, header, run_count)?;
    file.set_len(complete_length).map_err(annotate)?;
    file.seek(SeekFrom::End(0)).map_err(annotate)?;
    if complete_length == 0 {
        writeln!(file, "{header}").map_err(annotate)?;
        file.flush().map_err(annotate)?;
    }
    Ok((file, finished))
}

/// Appends rows to the table, each flushed to the file as one write.
#[derive(Debug)]
pub struct RowWriter {
    file: File,
    path: PathBuf,
}

impl RowWriter {
    pub fn new(file: File, path: &Path) -> Self {
        Self {
            file,
            path: path.to_owned(),
        }
    }

    /// Writes one row (its fields already CSV, [`field`] and [`number`]) and flushes it.
    pub fn write_row(&mut self, fields: &[String]) -> Result<(), String> {
        let mut line = fields.join(",");
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
}

/// Calls `each` with the fields of every row of a table (the header skipped).
pub fn for_each_row(
    path: &Path,
    mut each: impl FnMut(&[String]) -> Result<(), String>,
) -> Result<(), String> {
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    for (i, line) in BufReader::new(file).lines().enumerate().skip(1) {
        let line = line.map_err(|e| format!("{} line {}: {e}", path.display(), i + 1))?;
        each(&split(&line))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip_through_split() {
        let fields = ["3", "a,b", "say \"hi\"", "two\nlines", ""];
        let line: Vec<String> = fields.iter().map(|f| field(f)).collect();
        let back = split(&line.join(","));
        assert_eq!(back, ["3", "a,b", "say \"hi\"", "two lines", ""]);
    }
}
