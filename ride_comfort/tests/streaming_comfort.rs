//! The streaming accumulator behind `wagon comfort` gives the same bits as the whole-record
//! functions, and a CSV streamed row by row gives what the record read whole gives.

mod common;

use common::{sine, white_noise};
use proptest::prelude::*;
use ride_comfort::{
    peak_abs, rms, weighted_rms, AccelerationRecord, Axis, ComfortError, ContinuousComfort,
    CsvOptions, CsvRows, MeanComfort, RecordAxis, RecordComfort, SperlingDirection,
    StreamingComfort, Weighting, RATE_LEAD_IN_ROWS,
};

/// The figures of `record` as the whole-record functions give them, one function per figure
/// (what `RecordComfort::of` computed before it streamed).
fn whole_record_figures(record: &AccelerationRecord) -> RecordComfort {
    let fs = record.sample_rate_hz;
    let signals: Vec<(Axis, &[f64])> = record
        .axes
        .iter()
        .map(|a| (a.axis, a.samples.as_slice()))
        .collect();
    let mean_comfort = MeanComfort::of(&signals, fs).unwrap();
    let axes = record
        .axes
        .iter()
        .map(|a| {
            let iso = match a.axis {
                Axis::Vertical => Weighting::Wk,
                _ => Weighting::Wd,
            };
            let sperling = match a.axis {
                Axis::Vertical => Some(SperlingDirection::Vertical),
                Axis::Lateral => Some(SperlingDirection::Lateral),
                Axis::Longitudinal => None,
            };
            let cc = ContinuousComfort::of(&a.samples, fs, a.axis).unwrap();
            ride_comfort::AxisComfort {
                axis: a.axis,
                source: a.column.clone(),
                peak_m_s2: peak_abs(&a.samples),
                rms_m_s2: rms(&a.samples),
                iso_2631_rms_m_s2: weighted_rms(&a.samples, fs, iso).unwrap(),
                iso_2631_weighting: iso,
                en_12299_rms_m_s2: weighted_rms(&a.samples, fs, a.axis.weighting()).unwrap(),
                en_12299_weighting: a.axis.weighting(),
                sperling_wz: sperling.map(|s| s.wz(&a.samples, fs).unwrap()),
                cc_max_m_s2: cc.max(),
                a_p95_m_s2: mean_comfort
                    .axes
                    .iter()
                    .find(|(axis, _)| *axis == a.axis)
                    .unwrap()
                    .1,
                cc,
            }
        })
        .collect();
    RecordComfort {
        sample_rate_hz: fs,
        samples: record.len(),
        axes,
        mean_comfort,
    }
}

/// A record of `axes`, each a sine on white noise of its own.
fn random_record(fs: f64, seconds: f64, axes: &[Axis], seed: u64) -> AccelerationRecord {
    let n = (seconds * fs) as usize;
    AccelerationRecord {
        sample_rate_hz: fs,
        axes: axes
            .iter()
            .enumerate()
            .map(|(k, &axis)| {
                let noise = white_noise(0.2 + 0.1 * k as f64, n, seed + k as u64);
                let tone = sine(0.3, 1.0 + 2.7 * k as f64, 0.1, fs, n);
                RecordAxis {
                    axis,
                    column: format!("a_{}", axis.letter()),
                    samples: noise.iter().zip(&tone).map(|(w, s)| w + s).collect(),
                }
            })
            .collect(),
    }
}

#[test]
fn the_streamed_figures_are_the_bits_of_the_whole_record_ones() {
    let record = random_record(
        1000.0,
        63.7,
        &[Axis::Longitudinal, Axis::Lateral, Axis::Vertical],
        7,
    );
    let streamed = RecordComfort::of(&record).unwrap();
    assert_eq!(streamed, whole_record_figures(&record));
    assert_eq!(streamed.mean_comfort.blocks, 12);
    assert_eq!(streamed.axes[2].cc.value_m_s2.len(), 59);
    // The accumulator can be asked part-way and goes on.
    let mut comfort = StreamingComfort::new(1000.0, &[(Axis::Vertical, "a_z".into())]).unwrap();
    let z = &record.axes[2].samples;
    for &x in &z[..4999] {
        comfort.push(&[x]).unwrap();
    }
    assert!(matches!(
        comfort.finish(),
        Err(ComfortError::SignalTooShort { needed: 5000, .. })
    ));
    for &x in &z[4999..] {
        comfort.push(&[x]).unwrap();
    }
    let vertical = &comfort.finish().unwrap().axes[0];
    assert_eq!(
        vertical.en_12299_rms_m_s2,
        streamed.axes[2].en_12299_rms_m_s2
    );
    assert_eq!(vertical.sperling_wz, streamed.axes[2].sperling_wz);
    let (axis, psd) = &comfort.spectra().unwrap()[0];
    assert_eq!(*axis, Axis::Vertical);
    assert_eq!(psd.resolution_hz(), 0.2);
}

#[test]
fn bad_rows_and_axes_are_refused() {
    let z = || (Axis::Vertical, "a_z".to_string());
    assert!(matches!(
        StreamingComfort::new(1000.0, &[]),
        Err(ComfortError::InvalidParameter { name: "axes", .. })
    ));
    assert!(matches!(
        StreamingComfort::new(1000.0, &[z(), z()]),
        Err(ComfortError::InvalidParameter { name: "axes", .. })
    ));
    assert!(matches!(
        StreamingComfort::new(100.0, &[z()]),
        Err(ComfortError::SampleRateTooLow { .. })
    ));
    let mut comfort = StreamingComfort::new(1000.0, &[z()]).unwrap();
    assert!(matches!(
        comfort.finish(),
        Err(ComfortError::EmptySignal { .. })
    ));
    comfort.push(&[0.1]).unwrap();
    assert!(matches!(
        comfort.push(&[0.1, 0.2]),
        Err(ComfortError::InvalidParameter { name: "row", .. })
    ));
    assert!(matches!(
        comfort.push(&[f64::NAN]),
        Err(ComfortError::NonFiniteSample { index: 1, .. })
    ));
    assert_eq!(comfort.samples(), 1);
}

/// `time,a_x,a_z` rows at `fs`, with the times of `time`.
fn csv_text(record: &AccelerationRecord, time: impl Fn(usize) -> f64) -> String {
    let mut text = String::from("time,a_x,a_z\n");
    for i in 0..record.len() {
        text.push_str(&format!(
            "{},{},{}\n",
            time(i),
            record.axes[0].samples[i],
            record.axes[1].samples[i]
        ));
    }
    text
}

#[test]
fn a_csv_streamed_row_by_row_gives_the_figures_of_the_record_read_whole() {
    let fs = 400.0;
    let record = random_record(fs, 30.0, &[Axis::Longitudinal, Axis::Vertical], 11);
    assert!(record.len() > 2 * RATE_LEAD_IN_ROWS);
    let text = csv_text(&record, |i| i as f64 / fs);
    let rows = CsvRows::new(text.as_bytes(), "ride.csv", &CsvOptions::default()).unwrap();
    let streamed = StreamingComfort::of_csv(rows).unwrap().finish().unwrap();
    let whole =
        AccelerationRecord::from_csv(text.as_bytes(), "ride.csv", &CsvOptions::default()).unwrap();
    assert_eq!(whole.axes[1].samples, record.axes[1].samples);
    assert_eq!(streamed, RecordComfort::of(&whole).unwrap());
    assert!((streamed.sample_rate_hz / fs - 1.0).abs() < 1e-12);

    // A gap after the lead-in rows is refused at its line (the header is line 1).
    let gap = RATE_LEAD_IN_ROWS + 500;
    let text = csv_text(&record, |i| (i + usize::from(i >= gap)) as f64 / fs);
    let rows = CsvRows::new(text.as_bytes(), "ride.csv", &CsvOptions::default()).unwrap();
    let e = StreamingComfort::of_csv(rows).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("ride.csv, line {}: time step", gap + 2)),
        "{e}"
    );
    // And a time that goes back.
    let text = csv_text(&record, |i| if i == gap { 0.0 } else { i as f64 / fs });
    let e = AccelerationRecord::from_csv(text.as_bytes(), "ride.csv", &CsvOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!(
            "ride.csv, line {}: time 0 s does not rise",
            gap + 2
        )),
        "{e}"
    );
    // A bad cell after the lead-in names its line and column.
    let mut lines: Vec<String> = csv_text(&record, |i| i as f64 / fs)
        .lines()
        .map(str::to_string)
        .collect();
    lines[gap + 1] = format!("{},0.1,oops", gap as f64 / fs);
    let text = lines.join("\n");
    let rows = CsvRows::new(text.as_bytes(), "ride.csv", &CsvOptions::default()).unwrap();
    let e = StreamingComfort::of_csv(rows).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "ride.csv, line {}: column `a_z`: `oops` is not a finite number",
            gap + 2
        )
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Any rate, length and set of axes: the streamed figures are the whole-record ones.
    #[test]
    fn any_record_streams_to_the_whole_record_figures(
        fs in 201.0f64..1200.0,
        seconds in 5.0f64..26.0,
        mask in 1usize..8,
        seed in any::<u64>(),
    ) {
        let axes: Vec<Axis> = Axis::ALL
            .into_iter()
            .enumerate()
            .filter(|(k, _)| mask & (1 << k) != 0)
            .map(|(_, a)| a)
            .collect();
        let record = random_record(fs, seconds, &axes, seed);
        prop_assume!(record.len() >= (5.0 * fs).round() as usize);
        prop_assert_eq!(RecordComfort::of(&record).unwrap(), whole_record_figures(&record));
    }
}
