//! A scenario file with unknown keys or bad YAML is refused with a message naming the file and the
//! key (or the line), from the library and from `wagon simulate` (issue 6, item 4). No DDS.

use std::path::Path;
use std::process::Command;

use launch_scripts::scenario::Scenario;

const GOOD: &str = "name: s
duration: 0.1
wagon:
  coach_mass: 20000.0
track:
  kind: steps
  step_times: [0.0, 0.0, 0.0, 0.0]
  amplitudes: [0.01, 0.01, 0.01, 0.01]
runs:
  - name: pid
    coupling: paper
    controller:
      gains: {kp: 1.0, ki: 0.0, kd: 0.0}
";

fn refused(text: &str) -> String {
    Scenario::parse(text, "my.yaml", Path::new("."))
        .expect_err("refused")
        .to_string()
}

#[test]
fn the_good_file_parses() {
    Scenario::parse(GOOD, "my.yaml", Path::new(".")).unwrap();
}

#[test]
fn unknown_keys_are_named_at_every_level() {
    for (from, to, key) in [
        ("duration: 0.1", "duratoin: 0.1", "duratoin"),
        ("  coach_mass: 20000.0", "  coach_mas: 20000.0", "coach_mas"),
        ("  kind: steps", "  kind: steps\n  slope: 1.0", "slope"),
        (
            "    coupling: paper",
            "    coupling: paper\n    colour: red",
            "colour",
        ),
        ("      gains:", "      gainz:", "gainz"),
    ] {
        let text = GOOD.replace(from, to);
        assert_ne!(text, GOOD, "{from}");
        let e = refused(&text);
        assert!(e.contains("my.yaml") && e.contains(key), "{key}: {e}");
    }
}

#[test]
fn bad_yaml_and_bad_values_say_where() {
    let e = refused(&GOOD.replace("[0.0, 0.0, 0.0, 0.0]", "[0.0, 0.0"));
    assert!(e.contains("my.yaml") && e.contains("line"), "{e}");
    let e = refused(&GOOD.replace("coupling: paper", "coupling: magnetic"));
    assert!(e.contains("my.yaml") && e.contains("magnetic"), "{e}");
    let e = refused(&GOOD.replace("coach_mass: 20000.0", "coach_mass: -1.0"));
    assert!(e.contains("my.yaml") && e.contains("coach_mass"), "{e}");
}

#[test]
fn wagon_simulate_exits_non_zero_naming_file_and_key() {
    let dir = std::env::temp_dir().join(format!("bad_scenario_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("typo.yaml");
    std::fs::write(&file, GOOD.replace("duration: 0.1", "duratoin: 0.1")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wagon"))
        .arg("simulate")
        .arg(&file)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("typo.yaml") && text.contains("duratoin"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
