//! Figures are written as PNGs of the right size, with something drawn on them, and bad input or
//! an unwritable path gives an error naming the file.

use std::collections::HashSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use wagon_plot::{
    bode_plot, paper_figures, psd_plot, time_plot, BodySeries, PlotError, RunSeries, Series,
    Spectrum, Transfer, COACH_ACCELERATION_PSD, HEIGHT, WIDTH,
};

/// A fresh, empty directory for one test under Cargo's scratch directory for integration tests.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("wagon_plot")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Decodes a PNG into (width, height, RGB bytes).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Checks size and that the figure is neither blank nor noise: mostly white background, a few
/// percent of drawn pixels, several distinct colours (text is anti-aliased, so many greys).
fn assert_figure(path: &Path) {
    assert!(path.is_file(), "{} not written", path.display());
    let (w, h, rgb) = decode(path);
    assert_eq!((w, h), (WIDTH, HEIGHT), "{}", path.display());
    let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let white = pixels.iter().filter(|p| **p == [255, 255, 255]).count();
    let drawn = pixels.len() - white;
    let fraction = drawn as f64 / pixels.len() as f64;
    assert!(
        (0.02..0.6).contains(&fraction),
        "{}: {:.1} % of the pixels are not background",
        path.display(),
        100.0 * fraction
    );
    let colours: HashSet<_> = pixels.iter().collect();
    assert!(
        colours.len() > 20,
        "{}: only {} distinct colours",
        path.display(),
        colours.len()
    );
}

/// Number of pixels close to `colour` (the lines' colours are exact in the bitmap).
fn count_colour(path: &Path, colour: [u8; 3]) -> usize {
    let (_, _, rgb) = decode(path);
    rgb.chunks_exact(3).filter(|p| **p == colour).count()
}

const BLUE: [u8; 3] = [31, 119, 180];
const RED: [u8; 3] = [214, 39, 40];

/// A damped response to 1 m steps at 0, 5, 10 and 15 s, rising by a quarter each time, sampled
/// at `rate` Hz for 20 s; `zeta` sets the damping.
fn step_response(rate: f64, zeta: f64) -> (Vec<f64>, BodySeries) {
    let n = (20.0 * rate) as usize + 1;
    let time: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
    let wn = 2.0 * PI * 1.2;
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let unit = |t: f64| {
        if t < 0.0 {
            (0.0, 0.0, 0.0)
        } else {
            let e = (-zeta * wn * t).exp();
            let (s, c) = (wd * t).sin_cos();
            let x = 1.0 - e * (c + zeta * wn / wd * s);
            let v = e * wn * wn / wd * s;
            let a = e * wn * wn * (c - zeta * wn / wd * s);
            (x, v, a)
        }
    };
    let mut body = BodySeries::default();
    for &t in &time {
        let (mut x, mut v, mut a) = (0.0, 0.0, 0.0);
        for t0 in [0.0, 5.0, 10.0, 15.0] {
            let (dx, dv, da) = unit(t - t0);
            x += 0.25 * dx;
            v += 0.25 * dv;
            a += 0.25 * da;
        }
        body.displacement.push(x);
        body.velocity.push(v);
        body.acceleration.push(a);
    }
    (time, body)
}

fn runs() -> Vec<RunSeries> {
    [("passive", 0.1), ("pid", 0.6)]
        .into_iter()
        .map(|(name, zeta)| {
            let (time, coach) = step_response(1000.0, zeta);
            let (_, bogie) = step_response(1000.0, zeta / 2.0);
            RunSeries {
                name: name.to_owned(),
                time,
                coach,
                bogie,
            }
        })
        .collect()
}

#[test]
fn paper_figures_writes_seven_proper_pngs() {
    let dir = scratch("paper").join("nested/figures");
    let written = paper_figures(&dir, &runs()).unwrap();
    let names: Vec<_> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_str().unwrap().to_owned())
        .collect();
    assert_eq!(
        names,
        [
            "coach_displacement.png",
            "bogie_displacement.png",
            "coach_velocity.png",
            "bogie_velocity.png",
            "coach_acceleration.png",
            "bogie_acceleration.png",
            COACH_ACCELERATION_PSD,
        ]
    );
    for path in &written {
        assert_eq!(path.parent().unwrap(), dir);
        assert_figure(path);
        // Both runs are drawn, each in its own colour.
        let (blue, red) = (count_colour(path, BLUE), count_colour(path, RED));
        assert!(
            blue > 300 && red > 300,
            "{}: {blue} blue, {red} red",
            path.display()
        );
    }
}

#[test]
fn time_plot_of_one_series_and_of_a_constant() {
    let dir = scratch("time");
    let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = t.iter().map(|t| (2.0 * PI * t).sin()).collect();
    let path = dir.join("sine.png");
    time_plot(
        &path,
        "Sine",
        "value (1)",
        &[Series {
            label: "sin",
            time: &t,
            values: &y,
        }],
    )
    .unwrap();
    assert_figure(&path);
    assert!(count_colour(&path, BLUE) > 500);
    assert_eq!(count_colour(&path, RED), 0);

    // A flat line and a single sample still give a sensible figure, not a panic.
    let flat = vec![0.5; t.len()];
    let path = dir.join("flat.png");
    time_plot(
        &path,
        "Flat",
        "value (1)",
        &[
            Series {
                label: "flat",
                time: &t,
                values: &flat,
            },
            Series {
                label: "one",
                time: &[1.0],
                values: &[0.5],
            },
        ],
    )
    .unwrap();
    assert_figure(&path);
}

#[test]
fn psd_plot_skips_the_dc_bin_and_zeros() {
    let dir = scratch("psd");
    let f: Vec<f64> = (0..=512).map(|k| k as f64 * 0.5).collect();
    let p: Vec<f64> = f
        .iter()
        .map(|&f| if f == 0.0 { 0.0 } else { 1e-2 / (1.0 + f * f) })
        .collect();
    let path = dir.join("psd.png");
    psd_plot(
        &path,
        "Spectrum",
        "PSD ((m/s²)²/Hz)",
        &[Spectrum {
            label: "lorentzian",
            frequency_hz: &f,
            density: &p,
        }],
    )
    .unwrap();
    assert_figure(&path);

    let zeros = vec![0.0; f.len()];
    let e = psd_plot(
        &dir.join("zeros.png"),
        "Spectrum",
        "PSD",
        &[Spectrum {
            label: "silent",
            frequency_hz: &f,
            density: &zeros,
        }],
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::EmptySeries { .. }), "{e:?}");
    assert!(e.to_string().contains("zeros.png") && e.to_string().contains("silent"));
}

#[test]
fn bad_input_is_an_error_naming_the_file() {
    let dir = scratch("bad");
    let path = dir.join("bad.png");
    let t = [0.0, 1.0, 2.0];

    let e = time_plot(&path, "t", "y", &[]).unwrap_err();
    assert!(matches!(e, PlotError::NoSeries { .. }), "{e:?}");
    assert_eq!(e.path(), path);

    let e = time_plot(
        &path,
        "t",
        "y",
        &[Series {
            label: "empty",
            time: &[],
            values: &[],
        }],
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::EmptySeries { .. }), "{e:?}");
    assert!(e.to_string().contains("bad.png") && e.to_string().contains("empty"));

    let e = time_plot(
        &path,
        "t",
        "y",
        &[Series {
            label: "short",
            time: &t,
            values: &[1.0, 2.0],
        }],
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::LengthMismatch {
                x_len: 3,
                y_len: 2,
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("bad.png") && msg.contains("`short`"), "{msg}");

    let e = time_plot(
        &path,
        "t",
        "y",
        &[Series {
            label: "nan",
            time: &t,
            values: &[1.0, f64::NAN, 2.0],
        }],
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::NonFinite { index: 1, .. }), "{e:?}");
    assert!(!path.exists(), "nothing is written for bad input");

    // A run whose coach series is shorter than its time: error naming the first figure.
    let mut runs = runs();
    runs[1].coach.displacement.pop();
    let e = paper_figures(&dir, &runs).unwrap_err();
    assert!(matches!(e, PlotError::LengthMismatch { .. }), "{e:?}");
    assert_eq!(e.path(), dir.join("coach_displacement.png"));

    // No runs at all.
    let e = paper_figures(&dir, &[]).unwrap_err();
    assert!(matches!(e, PlotError::NoSeries { .. }), "{e:?}");

    // Time that is not uniformly sampled cannot give a spectrum.
    let mut runs = self::runs();
    runs[0].time[100] += 0.0005;
    let e = paper_figures(&dir, &runs).unwrap_err();
    assert!(matches!(e, PlotError::NonUniformTime { .. }), "{e:?}");
    assert_eq!(e.path(), dir.join(COACH_ACCELERATION_PSD));

    // Bad input is found before anything is written.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn unwritable_path_is_an_error_naming_it() {
    let dir = scratch("unwritable");
    let t = [0.0, 1.0];
    let series = [Series {
        label: "a",
        time: &t,
        values: &t,
    }];

    // The parent is missing.
    let path = dir.join("missing").join("figure.png");
    let e = time_plot(&path, "t", "y", &series).unwrap_err();
    assert!(matches!(e, PlotError::Write { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains(&*path.to_string_lossy()), "{msg}");

    // The path is a directory.
    let e = time_plot(&dir, "t", "y", &series).unwrap_err();
    assert!(matches!(e, PlotError::Write { .. }), "{e:?}");
    assert!(e.to_string().contains(&*dir.to_string_lossy()));

    // The figure directory cannot be created because a file stands in the way.
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let e = paper_figures(&blocker.join("figs"), &runs()).unwrap_err();
    assert!(matches!(e, PlotError::CreateDir { .. }), "{e:?}");
    assert!(e.to_string().contains("blocker"), "{e}");
}

#[test]
fn bode_plot_writes_magnitude_and_phase_and_refuses_a_short_phase() {
    let dir = scratch("bode");
    // A damped oscillator at 1 Hz: |H| and arg H, the phase wrapped to ±180°.
    let f: Vec<f64> = (0..400)
        .map(|i| 0.1 * 1000f64.powf(i as f64 / 399.0))
        .collect();
    let h: Vec<(f64, f64)> = f
        .iter()
        .map(|&f| {
            let (re, im) = (1.0 - f * f, 0.4 * f);
            let delay = -2.0 * PI * f * 0.3;
            (
                (re * re + im * im).sqrt().recip(),
                (-im.atan2(re) + delay).to_degrees(),
            )
        })
        .collect();
    let magnitude: Vec<f64> = h.iter().map(|p| p.0).collect();
    let phase: Vec<f64> = h
        .iter()
        .map(|p| (p.1 + 180.0).rem_euclid(360.0) - 180.0)
        .collect();
    let transfer = Transfer {
        label: "oscillator",
        frequency_hz: &f,
        magnitude: &magnitude,
        phase_deg: &phase,
    };
    let (m, p) = (dir.join("magnitude.png"), dir.join("phase.png"));
    bode_plot(&m, &p, "oscillator", "|H|", &[transfer]).unwrap();
    assert_figure(&m);
    assert_figure(&p);
    let short = Transfer {
        phase_deg: &phase[1..],
        ..transfer
    };
    match bode_plot(&m, &p, "oscillator", "|H|", &[short]) {
        Err(PlotError::LengthMismatch { y_name, .. }) => assert_eq!(y_name, "phases"),
        other => panic!("{other:?}"),
    }
}
