//! RunningComfort against the batch functions on the last window.

mod common;

use common::{rel_err, sine};
use ride_comfort::{
    peak_abs, rms, sperling_wz, weighted_rms, Axis, ComfortError, ComfortLabel, ContinuousComfort,
    RunningComfort, Weighting, WeightingFilter,
};

/// 30 s of a 3 Hz, 0.8 m/s² sine at 1 kHz through a 10 s window. The running figures must
/// equal the batch functions applied to the last 10 s: exactly (to rounding) for peak, RMS
/// and Sperling, and for the Wk RMS against the continuously filtered stream; against
/// `weighted_rms` of the last window alone (whose filter starts at rest) within 1 %, and
/// against the analytic A·|Wk(3 Hz)|/√2 within 0.2 %.
#[test]
fn running_equals_batch_on_last_window() {
    let (fs, window_s) = (1000.0, 10.0);
    let (a, f) = (0.8, 3.0);
    let x = sine(a, f, 0.2, fs, 30_000);
    let mut running = RunningComfort::new(fs, window_s).unwrap();
    for &v in &x {
        running.push(v).unwrap();
    }
    assert!(running.is_full());
    assert_eq!(running.window_len(), 10_000);
    let last = &x[x.len() - 10_000..];
    assert_eq!(running.window(), last);

    assert_eq!(running.peak(), peak_abs(last));
    assert!(rel_err(running.rms(), rms(last)) < 1e-12);
    assert!(
        rel_err(
            running.sperling_wz().unwrap(),
            sperling_wz(last, fs).unwrap()
        ) < 1e-12
    );

    let mut filter = WeightingFilter::new(Weighting::Wk, fs).unwrap();
    let weighted = filter.filter(&x);
    let aw = running.weighted_rms_wk();
    assert!(rel_err(aw, rms(&weighted[weighted.len() - 10_000..])) < 1e-12);
    assert!(rel_err(aw, weighted_rms(last, fs, Weighting::Wk).unwrap()) < 0.01);
    let analytic = a * Weighting::Wk.magnitude(f) / 2f64.sqrt();
    assert!(rel_err(aw, analytic) < 0.002, "{aw} vs {analytic}");
    assert_eq!(
        running.label(),
        ComfortLabel::from_weighted_rms(analytic).unwrap()
    );
}

/// The EN 12299 figures of `/ride/comfort`: the Wb RMS over a 10 s window equals the Wb-filtered
/// stream's last 10 s, and Cc_z, always the last 5 s, equals the last value of the batch
/// [`ContinuousComfort`] of the vertical axis — also before a full 5 s, when it covers what has
/// arrived.
#[test]
fn wb_rms_over_the_window_and_cc_over_the_last_five_seconds() {
    let fs = 1000.0;
    let x: Vec<f64> = sine(0.8, 1.2, 0.1, fs, 23_000)
        .iter()
        .zip(sine(0.3, 9.0, 0.7, fs, 23_000))
        .map(|(a, b)| a + b)
        .collect();
    let mut running = RunningComfort::new(fs, 10.0).unwrap();
    for &v in &x[..3_000] {
        running.push(v).unwrap();
    }
    let wb = WeightingFilter::new(Weighting::Wb, fs).unwrap().filter(&x);
    assert!(rel_err(running.continuous_comfort_vertical(), rms(&wb[..3_000])) < 1e-12);
    for &v in &x[3_000..] {
        running.push(v).unwrap();
    }
    let f = running.figures();
    assert!(rel_err(f.weighted_rms_wb, rms(&wb[wb.len() - 10_000..])) < 1e-12);
    let cc = ContinuousComfort::of(&x, fs, Axis::Vertical).unwrap();
    let last_cc = *cc.value_m_s2.last().unwrap();
    assert!(
        rel_err(f.continuous_comfort_cc_z, last_cc) < 1e-12,
        "{f:?} vs {last_cc}"
    );
    // Wb passes 1.2 Hz nearly unweighted but cuts 9 Hz: the figures see the difference.
    assert!(f.weighted_rms_wb < f.rms && f.weighted_rms_wb != f.weighted_rms_wk);
    running.reset();
    assert_eq!(running.continuous_comfort_vertical(), 0.0);
}

#[test]
fn partial_window_and_reset() {
    let mut running = RunningComfort::new(1000.0, 1.0).unwrap();
    assert!(running.is_empty());
    assert_eq!(running.weighted_rms_wk(), 0.0);
    assert_eq!(running.peak(), 0.0);
    assert!(running.sperling_wz().is_err());
    for v in [0.1, -0.4, 0.2] {
        running.push(v).unwrap();
    }
    assert_eq!(running.len(), 3);
    assert!(!running.is_full());
    assert_eq!(running.peak(), 0.4);
    running.reset();
    assert!(running.is_empty());
}

/// A bad sample is refused and leaves window and filter as they were.
#[test]
fn non_finite_sample_is_refused_without_side_effects() {
    let x = sine(0.5, 2.0, 0.0, 500.0, 3000);
    let mut clean = RunningComfort::new(500.0, 2.0).unwrap();
    let mut dirty = RunningComfort::new(500.0, 2.0).unwrap();
    for (i, &v) in x.iter().enumerate() {
        clean.push(v).unwrap();
        dirty.push(v).unwrap();
        if i == 1500 {
            assert!(matches!(
                dirty.push(f64::NAN),
                Err(ComfortError::NonFiniteSample { .. })
            ));
            assert!(dirty.push(f64::INFINITY).is_err());
        }
    }
    assert_eq!(clean.window(), dirty.window());
    assert_eq!(clean.weighted_rms_wk(), dirty.weighted_rms_wk());
}

#[test]
fn bad_construction_is_an_error() {
    assert!(matches!(
        RunningComfort::new(0.0, 10.0),
        Err(ComfortError::InvalidSampleRate(_))
    ));
    assert!(matches!(
        RunningComfort::new(100.0, 10.0),
        Err(ComfortError::SampleRateTooLow { .. })
    ));
    for window_s in [0.0, -1.0, f64::NAN, f64::INFINITY, 0.001] {
        assert!(
            matches!(
                RunningComfort::new(1000.0, window_s),
                Err(ComfortError::InvalidParameter {
                    name: "window_s",
                    ..
                })
            ),
            "{window_s}"
        );
    }
}

/// `figures()` gathers the getters, and `of_series` over a whole recording equals a running
/// calculator fed the same samples (what `wagon_bag analyze` and `/ride/comfort` rely on).
#[test]
fn figures_and_of_series_agree_with_the_getters() {
    let fs = 1000.0;
    let x = sine(1.2, 1.5, 0.3, fs, 7_500);
    let mut running = RunningComfort::new(fs, 5.0).unwrap();
    for &v in &x {
        running.push(v).unwrap();
    }
    let f = running.figures();
    assert_eq!(f.samples, 5_000);
    assert_eq!(f.window_s, 5.0);
    assert_eq!(f.weighted_rms_wk, running.weighted_rms_wk());
    assert_eq!(f.label, running.label());
    assert_eq!(f.sperling_wz, Some(running.sperling_wz().unwrap()));
    assert_eq!(f.peak, running.peak());
    assert_eq!(f.rms, running.rms());
    assert_eq!(RunningComfort::of_series(&x, fs, 5.0).unwrap(), f);

    let mut bad = x.clone();
    bad[4321] = f64::INFINITY;
    assert!(matches!(
        RunningComfort::of_series(&bad, fs, 5.0),
        Err(ComfortError::NonFiniteSample { index: 4321, .. })
    ));
    assert!(RunningComfort::of_series(&x, fs, 0.0).is_err());
    let short = RunningComfort::new(fs, 5.0).unwrap().figures();
    assert_eq!((short.samples, short.sperling_wz), (0, None));
}

/// Reports fall due at the first sample at or after each whole period, with the figures of
/// every sample so far; a bad sample is left out and reported.
#[test]
fn periodic_comfort_reports_once_per_period() {
    let mut p = ride_comfort::PeriodicComfort::new(&["coach", "bogie"], 1000.0, 1.0, 1_000_000_000)
        .unwrap();
    let mut reference = RunningComfort::new(1000.0, 1.0).unwrap();
    let mut due_at = Vec::new();
    // 3 ms steps: 1 s is not a multiple, so reports come at 1.002 s, 2.001 s, 3.0 s.
    for k in 0..=1000u64 {
        let a = (k as f64 * 0.05).sin();
        reference.push(a).unwrap();
        let bogie = if k == 10 { f64::NAN } else { -a };
        let (due, refused) = p.push(k * 3_000_000, &[a, bogie]);
        assert_eq!(refused.len(), usize::from(k == 10));
        if let Some(figures) = due {
            assert_eq!(figures[0], ("coach", reference.figures()));
            due_at.push(k * 3);
        }
    }
    assert_eq!(due_at, [1002, 2001, 3000]);
    assert!(ride_comfort::PeriodicComfort::new(&["coach"], 1000.0, 1.0, 0).is_err());
    assert!(ride_comfort::PeriodicComfort::new(&["coach"], 100.0, 1.0, 1).is_err());
}
