//! `wagon run` with DDS Security (`ROS_SECURITY_*`, enclaves per node in an SROS2-style keystore
//! that tests/security/make_keystore.sh makes with openssl): the secured run is `wagon simulate`'s
//! to the bit, while a recorder without an identity, or with one of another CA, records none of
//! its messages; a node without its enclave is refused under Enforce, and runs unsecured under
//! Permissive (where the same recorder does record: the control that lets the first test fail).
//!
//! RustDDS 0.15.1's crypto now and then fails to decode a message ("ring ... Unspecified",
//! tests/RELIABILITY-soak-security.md); when the monitor then misses a step, `wagon run` says so
//! and fails; now and then a peer's secure handshake never completes, and `wagon run` gives up
//! waiting for its publishers. The secured test tries its run up to five times and accepts
//! those two failures only, each in a NOTICE.
//!
//! These open DDS, so they run only inside the private network namespace of tests/run.sh.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use common::{assert_same_rows, bin_dir, check, temp_dir, wagon};

/// The participants of `wagon run --no-record`: the three nodes and its monitor.
const RUN_ENCLAVES: [&str; 4] = [
    "/track_input",
    "/wagon_plant",
    "/pid_controller",
    "/wagon_run_monitor",
];

fn keystore(dir: &Path, enclaves: &[&str]) -> PathBuf {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/security/make_keystore.sh");
    let out = Command::new("bash")
        .arg(script)
        .arg(dir)
        .args(enclaves)
        .output()
        .expect("bash tests/security/make_keystore.sh");
    check(out, "make_keystore.sh");
    dir.to_owned()
}

/// The paper scenario, two seconds of it.
fn short_paper(dir: &Path) -> PathBuf {
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.yaml");
    let text = std::fs::read_to_string(paper).unwrap();
    let short = text
        .replace("duration: 20.0", "duration: 2.0")
        .replace("settle_after: 15.0", "settle_after: 1.0");
    assert_ne!(
        short, text,
        "paper.yaml no longer has the keys this test shortens"
    );
    let path = dir.join("short_paper.yaml");
    std::fs::write(&path, short).unwrap();
    path
}

/// The short paper scenario with its `pid` run only.
fn short_pid(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(short_paper(dir)).unwrap();
    let mut scenario: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    let runs = scenario["runs"].as_sequence_mut().expect("runs");
    runs.retain(|run| run["name"].as_str() == Some("pid"));
    assert_eq!(runs.len(), 1, "paper.yaml has no run named pid");
    let path = dir.join("short_pid.yaml");
    std::fs::write(&path, serde_yaml::to_string(&scenario).unwrap()).unwrap();
    path
}

/// `ROS_SECURITY_*` for `keystore` (none for `None`).
fn security(command: &mut Command, keystore: Option<&Path>, strategy: &str) {
    command
        .env_remove("ROS_SECURITY_ENABLE")
        .env_remove("ROS_SECURITY_KEYSTORE")
        .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .env("ROS_SECURITY_STRATEGY", strategy);
    if let Some(keystore) = keystore {
        command
            .env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_KEYSTORE", keystore);
    }
}

/// A `wagon_bag record` of /wagon/state beside the run, as another participant would listen.
struct Eavesdropper {
    child: Child,
    bag: PathBuf,
}

impl Eavesdropper {
    fn start(bag: PathBuf, domain: &str, keystore: Option<&Path>) -> Eavesdropper {
        let mut command = Command::new(bin_dir().join("wagon_bag"));
        command
            .args(["record", "/wagon/state", "--max-duration", "120", "-o"])
            .arg(&bag)
            .env("ROS_DOMAIN_ID", domain)
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        security(&mut command, keystore, "Enforce");
        let child = command.spawn().expect("wagon_bag record");
        Eavesdropper { child, bag }
    }

    /// Stops the recorder; the messages it recorded.
    fn messages(self) -> u64 {
        // SIGINT: the recorder finishes its bag, as after Ctrl-C.
        let pid = self.child.id().to_string();
        check(
            Command::new("kill").args(["-INT", &pid]).output().unwrap(),
            "kill -INT",
        );
        let out = self.child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "wagon_bag record: {}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let info = check(
            Command::new(bin_dir().join("wagon_bag"))
                .arg("info")
                .arg(&self.bag)
                .output()
                .unwrap(),
            "wagon_bag info",
        );
        info.lines()
            .find_map(|l| l.strip_prefix("Messages:"))
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or_else(|| panic!("no message count in {info}"))
    }
}

fn wagon_run(
    scenario: &Path,
    out: &Path,
    domain: &str,
    keystore: &Path,
    strategy: &str,
) -> Command {
    let mut command = Command::new(wagon());
    command
        .arg("run")
        .arg(scenario)
        .arg("--no-record")
        .arg("--trace-csv")
        .arg(out.join("trace"))
        .arg("--out")
        .arg(out.join("run"))
        .env("ROS_DOMAIN_ID", domain)
        .env("WAGON_BIN_DIR", bin_dir());
    security(&mut command, Some(keystore), strategy);
    command
}

fn simulated(scenario: &Path, dir: &Path) -> PathBuf {
    let out = dir.join("simulated");
    check(
        Command::new(wagon())
            .arg("simulate")
            .arg(scenario)
            .arg("--trace-csv")
            .arg(&out)
            .output()
            .unwrap(),
        "wagon simulate",
    );
    out
}

fn assert_same_traces(expected: &Path, got: &Path, runs: &[&str]) {
    for run in runs {
        let csv = format!("{run}.csv");
        assert_same_rows(&expected.join(&csv), &got.join(&csv), 2_001, run);
    }
}

/// How many times the secured run is tried before the test fails: RustDDS's secure discovery
/// or decoding fails a run now and then (3 of 7 here), so that all five fail about once in 100.
const SECURED_ATTEMPTS: usize = 5;

/// What a secured run may fail with, from RustDDS's security: a peer's handshake that never
/// completes, or messages it could not decode.
const RUSTDDS_SECURITY_FAILURES: [&str; 2] = [
    "appeared within 60 s",
    "the monitor did not receive every step",
];

#[test]
fn a_secured_run_is_the_simulation_and_outsiders_hear_nothing() {
    require_netns!();
    let dir = temp_dir("security_enforce");
    let scenario = short_pid(&dir);
    let expected = simulated(&scenario, &dir);
    let keystore = keystore(&dir.join("keystore"), &RUN_ENCLAVES);
    let rogue = keystore_of_another_ca(&dir);
    for attempt in 0..SECURED_ATTEMPTS {
        // A domain of its own: the last attempt's participants are not in this one's discovery.
        let domain = (120 + 3 * attempt).to_string();
        let attempt_dir = dir.join(format!("attempt_{attempt}"));
        let unsecured = Eavesdropper::start(attempt_dir.join("unsecured"), &domain, None);
        let other_ca = Eavesdropper::start(attempt_dir.join("other_ca"), &domain, Some(&rogue));
        let out = wagon_run(&scenario, &attempt_dir, &domain, &keystore, "Enforce")
            .output()
            .unwrap();
        assert_eq!(
            unsecured.messages(),
            0,
            "an unsecured recorder heard the run"
        );
        assert_eq!(
            other_ca.messages(),
            0,
            "a recorder of another CA heard the run"
        );
        if out.status.success() {
            assert_same_traces(&expected, &attempt_dir.join("trace"), &["pid"]);
            return;
        }
        let err = String::from_utf8_lossy(&out.stderr);
        let known = RUSTDDS_SECURITY_FAILURES.iter().any(|f| err.contains(f));
        assert!(known, "the secured run failed: {err}");
        let last = err.lines().last().unwrap_or("");
        println!("NOTICE: secured run {attempt} failed in RustDDS's security: {last}");
    }
    panic!("{SECURED_ATTEMPTS} secured runs failed (NOTICE lines above)");
}

fn keystore_of_another_ca(dir: &Path) -> PathBuf {
    keystore(&dir.join("rogue"), &["/wagon_recorder"])
}

#[test]
fn a_node_without_its_enclave_is_refused_under_enforce() {
    // Refused before DDS opens; in the namespace all the same, should it not be.
    require_netns!();
    let dir = temp_dir("security_missing");
    let others: Vec<&str> = RUN_ENCLAVES
        .into_iter()
        .filter(|e| *e != "/pid_controller")
        .collect();
    let keystore = keystore(&dir.join("keystore"), &others);
    let mut command = Command::new(bin_dir().join("pid_controller"));
    command.env("ROS_DOMAIN_ID", "121");
    security(&mut command, Some(&keystore), "Enforce");
    let out = command.output().unwrap();
    assert!(
        !out.status.success(),
        "pid_controller ran without its enclave"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ROS_SECURITY_STRATEGY=Enforce")
            && err.contains("enclaves/pid_controller lacks identity_ca.cert.pem"),
        "{err}"
    );
    // --enclave names another one, which the keystore has.
    let mut command = Command::new(bin_dir().join("pid_controller"));
    command
        .args(["--ros-args", "--enclave", "/nowhere"])
        .env("ROS_DOMAIN_ID", "121");
    security(&mut command, Some(&keystore), "Enforce");
    let err = String::from_utf8_lossy(&command.output().unwrap().stderr).into_owned();
    assert!(err.contains("enclaves/nowhere lacks"), "{err}");
}

#[test]
fn without_enclaves_permissive_runs_unsecured_and_is_heard() {
    require_netns!();
    let dir = temp_dir("security_permissive");
    let scenario = short_paper(&dir);
    let expected = simulated(&scenario, &dir);
    let empty = dir.join("empty_keystore");
    std::fs::create_dir_all(empty.join("enclaves")).unwrap();
    let domain = "122";
    let listener = Eavesdropper::start(dir.join("unsecured"), domain, None);
    let out = wagon_run(&scenario, &dir, domain, &empty, "Permissive")
        .output()
        .unwrap();
    check(out, "wagon run, permissive");
    assert_same_traces(&expected, &dir.join("trace"), &["passive", "pid"]);
    assert!(
        listener.messages() > 0,
        "the unsecured recorder heard nothing"
    );
}
