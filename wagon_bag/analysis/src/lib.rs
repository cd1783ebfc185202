//! `wagon_bag analyze`: the figures of a recorded wagon run, from the bag alone.
//!
//! A bag of this project's topics (`/wagon/state`, `/coach/accelerometer`, `/bogie/accelerometer`,
//! `/actuator/force`, `/actuator/force_command`, `/track/irregularity`; as `wagon run` records them,
//! or as `ros2 bag record` does) is decoded with the message structs and CDR codec of `wagon_msgs` and the same
//! parsers the nodes use (`wagon_msgs::wire`), its samples are aligned by their header stamps (sim
//! time, one row per control step), and the figures are those of `ride_comfort::report` — the ones
//! `wagon simulate` prints, computed by the same code from the same series. So for a run recorded
//! by `wagon run`, `analyze` gives `wagon simulate`'s numbers bit for bit.
//!
//! * [`AnalyzeOptions`] / [`run`]: the command (`BAG [--compare OTHER_BAG] [--plot DIR] [--csv DIR]
//!   [--settle-after S] [--band M] [--json]`), its options as a plain struct; the command line
//!   that fills them in is `wagon_bag_cli`'s.
//! * [`BagRun`]: a bag opened as a wagon run: its [`RunInfo`] (from `metadata.yaml` `custom_data`,
//!   which `wagon run` writes), its control period and the topics it has; [`BagRun::read`] gives
//!   the [`RunData`].
//! * [`imu_record`]: any Imu topic of any bag as a `ride_comfort::AccelerationRecord`, for
//!   `wagon comfort BAG --topic T`.
//! * [`Assembler`]: turns serialized messages, in the order they arrived, into rows; used for a
//!   bag and by `wagon run --no-record` for the live messages, so there is one decode path.
//!
//! # Alignment
//!
//! Each topic's messages arrive in stamp order (one reliable writer), the topics interleaved.
//! The row of stamp *s* is complete once every topic the run has has delivered a stamp after *s*
//! (or the input ended): only the rows in between are held, so memory stays small whatever the
//! length of the run, apart from the coach and bogie series the figures need (7 values per step).
//! A step without a message of a topic is counted (and named) as missing; the figures need every
//! step of `/wagon/state` and both accelerometers.
//!
//! # Metadata
//!
//! `custom_data` keys ([`RunInfo::to_custom_data`]): `scenario`, `run`, `coupling`,
//! `settle_after`, `settling_band`, `control_period`, `physics_step`, `duration` (numbers printed
//! round-trip exact). Without them the run is named after the bag, the control period is the
//! spacing of the first two `/wagon/state` stamps, and settling is measured from t = 0 within
//! ±0.02 m unless `--settle-after` / `--band` say otherwise.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use ride_comfort::report::{
    improvements, table, BodySignals, RunFigures, TraceCsv, TraceRow, REPORTED_BODIES,
};
use ride_comfort::{ComfortError, RunningComfort, WindowComfort};
use serde_json::json;
use wagon_msgs::msg::{Imu, JointState, WrenchStamped};
use wagon_msgs::topics::{self, TopicInfo, BODY_NAMES};
use wagon_msgs::wire;
use wagon_plant::{BOGIE, COACH};
use wagon_plot::{PlotError, RunSeries};

use wagon_bag::{Bag, BagError, ReadOptions};

mod assemble;
mod bag_run;
mod command;
mod imu;
mod run_info;
mod signal;
mod two_bogie;

pub use assemble::*;
pub use bag_run::*;
pub use command::*;
pub use imu::imu_record;
pub use run_info::*;
pub use signal::*;
pub use two_bogie::*;

/// Why a bag could not be analysed. Each names the bag and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The bag lacks (or has other types on) the topics the figures need.
    #[error("{path}: not a bag of a wagon run: {detail}", path = path.display())]
    NotAWagonRun {
        path: PathBuf,
        /// The needed topics that are missing or empty.
        missing: Vec<&'static str>,
        detail: String,
    },
    /// The bag's metadata or messages do not give a usable run (bad custom_data, no control
    /// period, steps missing).
    #[error("{path}: {detail}", path = path.display())]
    Invalid { path: PathBuf, detail: String },
    /// The figures cannot be computed from the series.
    #[error("{path}: cannot compute the figures of run `{run}`: {source}", path = path.display())]
    Figures {
        path: PathBuf,
        run: String,
        source: ComfortError,
    },
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("{0}")]
    Usage(String),
}

type Result<T> = std::result::Result<T, AnalyzeError>;
