//! `wagon run` over DDS against `wagon simulate` in one process, on one host and on several.
//!
//! These open DDS, so they run only inside the private network namespace of tests/run.sh
//! (WAGON_NETNS=1 and loopback as the only interface); elsewhere they print a notice and pass.

mod common;

use std::process::Command;

use common::{assert_same_rows, bin_dir, check, rows, temp_dir, wagon};

#[test]
fn wagon_run_paper_equals_wagon_simulate_paper_sample_for_sample() {
    require_netns!();
    let dir = temp_dir("run_paper");
    let simulated = check(
        Command::new(wagon())
            .args(["simulate", "paper", "--trace-csv"])
            .arg(dir.join("simulated"))
            .output()
            .unwrap(),
        "wagon simulate paper",
    );
    let over_dds = check(
        Command::new(wagon())
            .args(["run", "paper", "--trace-csv"])
            .arg(dir.join("dds"))
            .arg("--out")
            .arg(dir.join("out"))
            .env("ROS_DOMAIN_ID", "31")
            .env("WAGON_BIN_DIR", bin_dir())
            .output()
            .unwrap(),
        "wagon run paper",
    );
    for run in ["passive", "pid"] {
        let csv = format!("{run}.csv");
        let (simulated, dds) = (dir.join("simulated"), dir.join("dds"));
        assert_same_rows(&simulated.join(&csv), &dds.join(&csv), 20_001, run);
    }
    // The same table, since it is computed from the same samples.
    assert_eq!(common::table(&simulated), common::table(&over_dds));
    assert!(common::table(&over_dds).contains("pid (paper)"));
}

/// Runs `script` with sh inside a child network namespace of its own (the test's namespace is
/// the "switch"); returns the namespace holder's pid.
struct Host {
    holder: std::process::Child,
}

impl Host {
    fn new() -> Host {
        let holder = Command::new("unshare")
            .args(["-n", "sleep", "600"])
            .spawn()
            .expect("unshare -n");
        std::thread::sleep(std::time::Duration::from_millis(200));
        Host { holder }
    }

    fn pid(&self) -> u32 {
        self.holder.id()
    }

    fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new("nsenter");
        c.args(["-t", &self.pid().to_string(), "-n", "--"])
            .arg(program);
        c
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let _ = self.holder.kill();
        let _ = self.holder.wait();
    }
}

/// `n` hosts, each a network namespace with a veth into bridge `bridge` of a "switch" namespace of
/// their own (not the test's, whose only interface must stay loopback: the DDS tests running beside
/// this one check it), with the address 10.77.0.(first + i)/24 and multicast routed to the veth.
/// The switch is the last element; every namespace goes when its holder is dropped.
fn hosts_on_a_bridge(bridge: &str, prefix: &str, first: usize, n: usize) -> Vec<Host> {
    let switch = Host::new();
    let in_switch = |script: String| {
        let status = switch
            .command("sh")
            .args(["-ec", &script])
            .status()
            .unwrap();
        assert!(status.success(), "{script}");
    };
    in_switch(format!(
        "ip link add {bridge} type bridge && ip link set {bridge} up && ip link set {bridge} multicast on"
    ));
    let mut hosts: Vec<Host> = (0..n).map(|_| Host::new()).collect();
    for (i, h) in hosts.iter().enumerate() {
        let (outer, inner) = (format!("{prefix}{i}"), format!("{prefix}{i}h"));
        in_switch(format!(
            "ip link add {outer} type veth peer name {inner} && ip link set {inner} netns {pid} && \
             ip link set {outer} master {bridge} && ip link set {outer} up",
            pid = h.pid()
        ));
        let status = h
            .command("sh")
            .args([
                "-ec",
                &format!(
                    "ip link set lo up; ip addr add 10.77.0.{a}/24 dev {inner}; ip link set {inner} up; \
                     ip link set {inner} multicast on; ip route add 224.0.0.0/4 dev {inner}",
                    a = first + i
                ),
            ])
            .status()
            .unwrap();
        assert!(status.success());
    }
    hosts.push(switch);
    hosts
}

/// With `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` nodes on one host are invisible to a recorder
/// (`wagon_bag record --all`) on another host of the same network and domain; without it the same
/// recorder records them (so the first half can fail).
#[test]
fn localhost_only_nodes_are_invisible_from_another_host() {
    require_netns!();
    let dir = temp_dir("localhost_only");
    let hosts = hosts_on_a_bridge("wagonbr1", "wlo", 31, 2);
    let plant_params = dir.join("plant.yaml");
    std::fs::write(
        &plant_params,
        "/wagon_plant:\n  ros__parameters:\n    coupling: passive\n    stepping: realtime\n    duration: 0.0\n    peer_timeout: 60.0\n",
    )
    .unwrap();
    for (domain, range, visible) in [("33", "LOCALHOST", false), ("34", "SUBNET", true)] {
        let mut plant = hosts[0]
            .command(bin_dir().join("wagon_plant"))
            .args(["--ros-args", "--params-file"])
            .arg(&plant_params)
            .env("ROS_DOMAIN_ID", domain)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", range)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let bag = dir.join(format!("seen_{range}"));
        let recorded = hosts[1]
            .command(bin_dir().join("wagon_bag"))
            .args(["record", "--all", "--max-duration", "4", "-o"])
            .arg(&bag)
            .env("ROS_DOMAIN_ID", domain)
            .output()
            .unwrap();
        let _ = plant.kill();
        let _ = plant.wait();
        check(recorded, "wagon_bag record on the other host");
        let metadata = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        assert_eq!(
            metadata.contains("/wagon/state"),
            visible,
            "{range}: {metadata}"
        );
    }
    let _ = Command::new("ip")
        .args(["link", "del", "wagonbr1"])
        .status();
}

#[test]
fn nodes_on_three_hosts_joined_by_veth_give_the_same_result() {
    require_netns!();
    let dir = temp_dir("three_hosts");
    // A bridge in the test's namespace joins three hosts, each with a veth and an address of its
    // own on 10.77.0.0/24; DDS discovery multicasts across the bridge only.
    let hosts = hosts_on_a_bridge("wagonbr0", "wgn", 11, 3);

    let simulated = dir.join("simulated");
    check(
        Command::new(wagon())
            .args(["simulate", "paper", "--trace-csv"])
            .arg(&simulated)
            .output()
            .unwrap(),
        "wagon simulate paper",
    );
    // `wagon run` on host 0 with its monitor, but its nodes placed on hosts 0, 1 and 2.
    let placement = format!(
        "wagon_plant={},track_input={},pid_controller={}",
        hosts[0].pid(),
        hosts[1].pid(),
        hosts[2].pid()
    );
    let out = hosts[0]
        .command(wagon())
        .args(["run", "paper", "--trace-csv"])
        .arg(dir.join("dds"))
        .arg("--out")
        .arg(dir.join("out"))
        .env("ROS_DOMAIN_ID", "32")
        .env("WAGON_BIN_DIR", bin_dir())
        .env("WAGON_NODE_NETNS", placement)
        .output()
        .unwrap();
    check(out, "wagon run paper on three hosts");
    for (node, host) in [
        ("wagon_plant", 0),
        ("track_input", 1),
        ("pid_controller", 2),
    ] {
        let log = std::fs::read_to_string(dir.join("out").join("pid").join(format!("{node}.log")))
            .unwrap();
        let expected = format!("in the network namespace of pid {}", hosts[host].pid());
        assert!(
            log.lines().next().unwrap_or("").contains(&expected),
            "{node} was not on host {host}: {log}"
        );
    }
    for run in ["passive", "pid"] {
        let a = rows(&simulated.join(format!("{run}.csv")));
        let b = rows(&dir.join("dds").join(format!("{run}.csv")));
        assert_eq!(a, b, "{run}: three hosts differ from one process");
    }
}

#[test]
fn a_node_that_dies_is_reported_with_its_last_log_lines() {
    require_netns!();
    let dir = temp_dir("node_dies");
    // The real plant and track, and a controller that fails at start the way a real one would
    // on a broken install.
    let bins = dir.join("bin");
    std::fs::create_dir_all(&bins).unwrap();
    for node in ["wagon_plant", "track_input"] {
        std::os::unix::fs::symlink(bin_dir().join(node), bins.join(node)).unwrap();
    }
    let fake = bins.join("pid_controller");
    std::fs::write(
        &fake,
        "#!/bin/sh\necho 'pid_controller: cannot load gains (simulated failure)'\nexit 3\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let scenario = dir.join("short.yaml");
    std::fs::write(
        &scenario,
        "name: short\nduration: 0.5\ntrack: {kind: steps}\nruns:\n  - name: pid\n    coupling: paper\n    controller: {gains: {kp: 269.4, ki: 4397.47, kd: 4.1263}}\n",
    )
    .unwrap();
    let out = Command::new(wagon())
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join("out"))
        .env("ROS_DOMAIN_ID", "33")
        .env("WAGON_BIN_DIR", &bins)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("`pid_controller` exited with exit status: 3"),
        "{err}"
    );
    assert!(
        err.contains("cannot load gains (simulated failure)"),
        "{err}"
    );
}
