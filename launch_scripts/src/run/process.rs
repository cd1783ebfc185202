//! The node processes of a run: started with their params file, logged, stopped.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::{io, RunError};

/// The node executable `name`: in `WAGON_BIN_DIR` if set; else beside the running `wagon` (a
/// Cargo target directory); else, for a `wagon` installed by `wagon install` as
/// `PREFIX/lib/launch_scripts/wagon`, the ament layout's `PREFIX/lib/<name>/<name>`.
pub fn node_executable(name: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os("WAGON_BIN_DIR") {
        return PathBuf::from(dir).join(name);
    }
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_owned))
        .unwrap_or_else(|| PathBuf::from("."));
    let beside = exe_dir.join(name);
    match exe_dir.parent().map(|lib| lib.join(name).join(name)) {
        Some(ament) if !beside.exists() && ament.exists() => ament,
        _ => beside,
    }
}

/// The network namespace (as the pid of a process in it) that `WAGON_NODE_NETNS` assigns to a
/// node: `WAGON_NODE_NETNS=wagon_plant=1234,track_input=1240` starts each listed node with
/// `nsenter -t PID -n`, as if on another host. Unlisted nodes run where `wagon run` runs.
pub(super) fn netns_of(node: &str) -> Option<String> {
    let spec = std::env::var("WAGON_NODE_NETNS").ok()?;
    spec.split(',')
        .filter_map(|pair| pair.split_once('='))
        .find(|(n, _)| n.trim() == node)
        .map(|(_, pid)| pid.trim().to_owned())
}

/// A node process with its log file; killed if dropped while still running.
pub(super) struct NodeProcess {
    pub(super) name: &'static str,
    pub(super) child: Child,
    pub(super) log: PathBuf,
}

impl NodeProcess {
    pub(super) fn start(name: &'static str, params: &Path, dir: &Path) -> Result<Self, RunError> {
        let path = node_executable(name);
        let log = dir.join(format!("{name}.log"));
        let mut file =
            fs::File::create(&log).map_err(io(format!("cannot create {}", log.display())))?;
        let netns = netns_of(name);
        {
            use std::io::Write as _;
            let place = netns.as_deref().map_or("here".to_owned(), |pid| {
                format!("in the network namespace of pid {pid}")
            });
            writeln!(file, "wagon run: starting {} {place}", path.display())
                .map_err(io(format!("cannot write {}", log.display())))?;
        }
        let err = file
            .try_clone()
            .map_err(io(format!("cannot open {}", log.display())))?;
        let mut command = match netns {
            Some(pid) => {
                let mut c = Command::new("nsenter");
                c.args(["-t", &pid, "-n", "--"]).arg(&path);
                c
            }
            None => Command::new(&path),
        };
        let child = command
            .args(["--ros-args", "--params-file"])
            .arg(params)
            .stdin(Stdio::null())
            .stdout(file)
            .stderr(err)
            .spawn()
            .map_err(|source| RunError::Spawn {
                node: name,
                path: path.clone(),
                source,
            })?;
        Ok(Self { name, child, log })
    }

    pub(super) fn tail(&self) -> String {
        let text = fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }

    pub(super) fn failure(&self, run: &str, status: std::process::ExitStatus) -> RunError {
        RunError::NodeFailed {
            node: self.name,
            run: run.to_owned(),
            status: status.to_string(),
            log: self.log.clone(),
            tail: self.tail(),
        }
    }

    /// SIGTERM, then SIGKILL after `grace`; returns the exit status.
    pub(super) fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
        if let Ok(Some(status)) = self.child.try_wait() {
            return Some(status);
        }
        // SAFETY-free: `kill` with a pid we own; std has no SIGTERM, so use the kill command.
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        self.child.wait().ok()
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
