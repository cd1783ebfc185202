//! Ride-comfort metrics for rail vehicles.
//!
//! A pure library (no ROS, no global state) of the figures rail-vehicle engineers use to
//! judge a ride:
//!
//! - time-domain figures: [`peak_abs`], [`rms`], [`settling_time`], [`settling_time_from`];
//! - frequency weightings of ISO 2631-1 (Wk vertical, Wd horizontal) and EN 12299 (Wb),
//!   analytic ([`Weighting::magnitude`]) and as streaming digital filters
//!   ([`WeightingFilter`]), the weighted RMS [`weighted_rms`] and its ISO 2631-1 Annex C
//!   verbal label [`ComfortLabel`];
//! - EN 12299's continuous comfort [`ContinuousComfort`] (Cc) and simplified mean comfort
//!   [`MeanComfort`] (N_MV) with its scale [`MeanComfortScale`];
//! - Sperling's ride index [`sperling_wz`] (vertical; [`SperlingDirection`] for lateral), from
//!   the acceleration PSD;
//! - Welch power spectral density [`welch_psd`];
//! - a running-window calculator for live streams, [`RunningComfort`];
//! - an acceleration record read from CSV, [`AccelerationRecord`], and all its figures,
//!   [`RecordComfort`] (what `wagon comfort` prints), streamed row by row from the file
//!   ([`CsvRows`] into [`StreamingComfort`]) so that an hour at 1 kHz is never held;
//! - [`report`]: the figures of a wagon run per body, the comparison table of runs and the
//!   per-sample CSV, from plain series (what `wagon simulate`, `wagon run` and
//!   `wagon_bag analyze` print).
//!
//! SI units throughout: accelerations in m/s², frequencies in Hz, times in s. Functions
//! that can be given meaningless input (empty signals, NaN samples, non-positive sample
//! rates) return a [`ComfortError`] naming what is wrong, or a documented value; none
//! panics.
//!
//! # Example
//!
//! ```
//! use ride_comfort::{sperling_wz, weighted_rms, welch_psd, ComfortLabel, Weighting};
//!
//! // 20 s of a 0.5 m/s², 4 Hz vertical vibration sampled at 1 kHz.
//! let fs = 1000.0;
//! let a: Vec<f64> = (0..20_000)
//!     .map(|i| 0.5 * (2.0 * std::f64::consts::PI * 4.0 * i as f64 / fs).sin())
//!     .collect();
//!
//! let aw = weighted_rms(&a, fs, Weighting::Wk)?; // ≈ 0.5 · 0.967 / √2 = 0.34 m/s²
//! assert!((aw - 0.342).abs() < 0.005);
//! assert_eq!(ComfortLabel::from_weighted_rms(aw)?, ComfortLabel::ALittleUncomfortable);
//!
//! let wz = sperling_wz(&a, fs)?; // (B(4 Hz)² · (50 cm/s²)²/2)^(1/6.67)
//! assert!((wz - 2.696).abs() < 0.01);
//!
//! let psd = welch_psd(&a, fs, 4096, 2048)?;
//! assert!((psd.total_power() - 0.125).abs() < 1e-3); // A²/2
//! # Ok::<(), ride_comfort::ComfortError>(())
//! ```

mod en12299;
mod error;
mod label;
mod psd;
mod record;
mod record_comfort;
pub mod report;
mod running;
mod sperling;
mod streaming_comfort;
mod time_domain;
mod weighting;

pub use en12299::{
    Axis, ContinuousComfort, MeanComfort, MeanComfortScale, CC_INTERVAL_S, EN12299_WINDOW_S,
    MEAN_COMFORT_PERCENTILE,
};
pub use error::ComfortError;
pub use label::ComfortLabel;
pub use psd::{hann_window, welch_psd, Psd, StreamingWelch};
pub use record::{
    even_sample_rate, AccelerationRecord, CsvOptions, CsvRows, RecordAxis, RecordError, UnevenTime,
    AXIS_COLUMNS, RATE_LEAD_IN_ROWS, TIME_COLUMN, TIME_STEP_TOLERANCE,
};
pub use record_comfort::{AxisComfort, RecordComfort};
pub use running::{PeriodicComfort, RunningComfort, WindowComfort, DEFAULT_COMFORT_WINDOW_S};
pub use sperling::{
    band_integral, sperling_vertical_weighting, sperling_wz, sperling_wz_of_psd,
    sperling_wz_of_sine, SperlingDirection, SPERLING_BAND_HZ, SPERLING_SEGMENT_S,
};
pub use streaming_comfort::StreamingComfort;
pub use time_domain::{peak_abs, rms, settling_time, settling_time_from};
pub use weighting::{weighted_rms, UpwardStep, Weighting, WeightingFilter, WeightingParameters};
