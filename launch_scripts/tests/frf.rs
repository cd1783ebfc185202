//! `wagon frf`: the frequency response of a scenario's or a vehicle's model, its JSON (the schema
//! of the `wagon frf` section of docs/DESIGN.md), its refusals and its figures.

mod common;

use std::process::Command;

use common::{check, temp_dir, wagon};

fn frf(args: &[&str]) -> std::process::Output {
    Command::new(wagon())
        .arg("frf")
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    let mut all = args.to_vec();
    all.push("--json");
    let text = check(frf(&all), &format!("wagon frf {}", all.join(" ")));
    serde_json::from_str(&text).unwrap()
}

fn array_len(v: &serde_json::Value, key: &str) -> usize {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("`{key}` is not an array: {v}"))
        .len()
}

#[test]
fn a_two_bogie_scenario_gives_every_field_of_the_schema() {
    let v = json(&["two_bogie_random", "--count", "300"]);
    assert_eq!(v["model"], "two_bogie");
    assert!(v["source"].as_str().unwrap().contains("two_bogie_random"));
    assert_eq!(array_len(&v, "frequency_hz"), 300);
    let f = v["frequency_hz"].as_array().unwrap();
    assert!((f[0].as_f64().unwrap() - 0.1).abs() < 1e-12);
    assert!((f[299].as_f64().unwrap() - 100.0).abs() < 1e-9);
    // Five outputs (three floor points, two bogies) × six inputs (four wheelsets, two actuators).
    let tfs = v["transfer_functions"].as_array().unwrap();
    assert_eq!(tfs.len(), 5 * 6);
    for tf in tfs {
        assert_eq!(array_len(tf, "re"), 300);
        assert_eq!(array_len(tf, "im"), 300);
        let input = tf["input"].as_str().unwrap();
        let unit = if input.starts_with("rail_height.") {
            "m/s^2 per m"
        } else {
            "m/s^2 per N"
        };
        assert_eq!(tf["unit"], unit, "{tf}");
    }
    assert!(tfs
        .iter()
        .any(|t| t["output"] == "car_body.centre.acceleration"
            && t["input"] == "rail_height.wheelset_1"));
    // The passive run is the open loop; the controlled ones close it (their own response).
    let runs = v["runs"].as_array().unwrap();
    let names: Vec<(&str, &str)> = runs
        .iter()
        .map(|r| (r["name"].as_str().unwrap(), r["loop"].as_str().unwrap()))
        .collect();
    assert_eq!(
        names,
        [
            ("passive", "open"),
            ("skyhook", "closed"),
            ("modal_skyhook", "closed"),
            ("lqg", "closed")
        ]
    );
    let run = &runs[0];
    assert_eq!(run["name"], "passive");
    assert_eq!(run["loop"], "open");
    assert_eq!(run["speed_m_s"], 40.0);
    assert_eq!(array_len(run, "profile_response"), 5);
    let stochastic = &run["stochastic"];
    assert_eq!(stochastic["track"], "FRA class 4");
    let band = stochastic["band_hz"].as_array().unwrap();
    assert!((band[0].as_f64().unwrap() - 0.4).abs() < 1e-12, "{band:?}");
    assert!((band[1].as_f64().unwrap() - 40.0).abs() < 1e-12, "{band:?}");
    let outputs = stochastic["outputs"].as_array().unwrap();
    assert_eq!(outputs.len(), 5);
    for o in outputs {
        assert_eq!(array_len(o, "psd_m2_s4_per_hz"), 300);
        for key in ["rms_m_s2", "wb_rms_m_s2", "wk_rms_m_s2", "sperling_wz"] {
            let x = o[key].as_f64().unwrap_or_else(|| panic!("{key}: {o}"));
            assert!(x.is_finite() && x > 0.0, "{key} = {x}");
        }
        // Wb weights the body modes around 1 Hz by about 0.4: well below the plain RMS.
        assert!(o["wb_rms_m_s2"].as_f64() < o["rms_m_s2"].as_f64());
    }
}

/// Each controller of `two_bogie_random` lowers the centre-floor Wb RMS of the stochastic
/// response, as it does in the time-domain runs of `wagon simulate`; the text shows every run.
#[test]
fn every_controller_lowers_the_stochastic_centre_floor_wb() {
    let v = json(&["two_bogie_random", "--count", "300"]);
    let centre_wb = |run: &serde_json::Value| {
        run["stochastic"]["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["output"] == "car_body.centre.acceleration")
            .unwrap()["wb_rms_m_s2"]
            .as_f64()
            .unwrap()
    };
    let runs = v["runs"].as_array().unwrap();
    let passive = centre_wb(&runs[0]);
    for run in &runs[1..] {
        let wb = centre_wb(run);
        assert!(
            wb < 0.95 * passive,
            "{}: {wb} vs passive {passive}",
            run["name"]
        );
    }
    let text = check(
        frf(&["two_bogie_random", "--count", "300"]),
        "wagon frf two_bogie_random",
    );
    for run in [
        "`passive` (open loop)",
        "`skyhook` (closed loop)",
        "`lqg` (closed loop)",
    ] {
        assert!(text.contains(run), "{run}: {text}");
    }
    assert!(text.contains("car_body.centre.acceleration"), "{text}");
    assert!(
        text.contains("FRA class 4") && text.contains("Wz"),
        "{text}"
    );
}

#[test]
fn the_paper_scenario_and_a_vehicle() {
    // The paper's track is steps in time: no run without --speed; with it and a class, one.
    let v = json(&["paper", "--count", "200"]);
    assert_eq!(v["model"], "paper");
    assert_eq!(array_len(&v, "transfer_functions"), 6 * 5);
    assert_eq!(array_len(&v, "runs"), 0);
    let v = json(&[
        "paper",
        "--count",
        "200",
        "--speed",
        "30",
        "--track-class",
        "5",
    ]);
    let run = &v["runs"][0];
    assert_eq!(run["name"], "passive");
    assert_eq!(run["stochastic"]["track"], "FRA class 5");
    assert_eq!(array_len(&run["stochastic"], "outputs"), 6);

    let v = json(&["manchester", "--count", "200", "--speed", "40"]);
    assert_eq!(v["model"], "two_bogie");
    assert_eq!(v["runs"][0]["stochastic"], serde_json::Value::Null);
    assert_eq!(array_len(&v["runs"][0], "profile_response"), 5);
}

#[test]
fn bad_options_are_refused_naming_them() {
    let refused = |args: &[&str], names: &[&str]| {
        let out = frf(args);
        assert!(!out.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        for name in names {
            assert!(err.contains(name), "{args:?}: `{name}` not in: {err}");
        }
    };
    refused(&["no_such_vehicle"], &["no_such_vehicle", "manchester"]);
    refused(&["manchester", "--low-hz", "0"], &["--low-hz"]);
    refused(
        &["manchester", "--low-hz", "10", "--high-hz", "5"],
        &["--high-hz", "--low-hz"],
    );
    refused(&["manchester", "--count", "1"], &["--count"]);
    refused(&["manchester", "--speed", "0"], &["--speed"]);
    refused(&["manchester", "--track-class", "9"], &["--track-class"]);
    // The track's band at 40 m/s, 0.4 … 40 Hz, is not inside a 1 … 100 Hz grid.
    refused(
        &["two_bogie_random", "--low-hz", "1"],
        &["frequency grid", "widen"],
    );
    let dir = temp_dir("frf_bad_vehicle");
    let file = dir.join("coach.yaml");
    std::fs::write(&file, "preset: manchester\nbogie_half_spacing: -1.0\n").unwrap();
    refused(&[file.to_str().unwrap()], &["bogie_half_spacing"]);
}

#[test]
fn plot_writes_decodable_bode_and_psd_figures() {
    let dir = temp_dir("frf_plot");
    let text = check(
        frf(&[
            "two_bogie_random",
            "--count",
            "300",
            "--plot",
            dir.to_str().unwrap(),
        ]),
        "wagon frf --plot",
    );
    for name in [
        "frf_bode_magnitude.png",
        "frf_bode_phase.png",
        "frf_psd_passive.png",
    ] {
        let path = dir.join(name);
        assert!(text.contains(&path.display().to_string()), "{text}");
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        assert_eq!(
            (info.width, info.height),
            (wagon_plot::WIDTH, wagon_plot::HEIGHT)
        );
        // Not a blank canvas: lines in several colours.
        let distinct: std::collections::HashSet<&[u8]> = buffer.chunks(3).collect();
        assert!(distinct.len() > 20, "{name}: {} colours", distinct.len());
    }
}
