//! PNG figures of railway-wagon runs, from plain data (no simulator types), so that both
//! `wagon simulate --plot` and a bag analyser can draw them.
//!
//! - [`time_plot`]: several runs of one quantity overlaid against time;
//! - [`psd_plot`]: several power spectral densities overlaid on log–log axes;
//! - [`bode_plot`]: the magnitude and phase of several frequency responses, two figures;
//! - [`paper_figures`]: the paper's set (coach and bogie displacement, velocity and acceleration,
//!   plus the coach-acceleration PSD) for a list of [`RunSeries`];
//! - [`floor_figures`]: the two-bogie coach's floor acceleration and its PSD at each floor
//!   position, for a list of [`FloorRunSeries`];
//! - [`band_plot`]: a study's figure against a swept quantity, a mean line per controller over the
//!   shaded spread of the seeds;
//! - [`heat_map`]: a study's figure over two swept quantities, a coloured, labelled cell each.
//!
//! Figures are [`WIDTH`]×[`HEIGHT`] px RGB PNGs. They are drawn in memory with the `plotters`
//! bitmap backend and written with the `png` crate; text uses DejaVu Sans embedded from the
//! `dejavu` crate, so no system font, fontconfig or freetype is needed.

mod error;
mod figures;
mod floor;
mod heat_map;
mod plot;
mod study;

pub use error::PlotError;
pub use figures::{paper_figures, psd_segment_len, BodySeries, RunSeries, COACH_ACCELERATION_PSD};
pub use floor::{floor_figures, FloorRunSeries};
pub use heat_map::{heat_map, Grid};
pub use plot::{bode_plot, psd_plot, time_plot, Series, Spectrum, Transfer, HEIGHT, WIDTH};
pub use study::{band_plot, Band};
