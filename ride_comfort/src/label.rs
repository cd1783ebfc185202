//! The verbal comfort scale of ISO 2631-1:1997 Annex C.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::ComfortError;

/// Likely reaction of passengers to a frequency-weighted RMS acceleration, after
/// ISO 2631-1:1997 Annex C (C.2.3, public transport).
///
/// The standard gives overlapping ranges (m/s²): not uncomfortable < 0.315; a little
/// uncomfortable 0.315–0.63; fairly uncomfortable 0.5–1; uncomfortable 0.8–1.6; very
/// uncomfortable 1.25–2.5; extremely uncomfortable > 2. To turn them into a function this
/// crate uses the **lower bound of the next class as the upper boundary of a class**, so a
/// label changes as soon as the standard admits the next, worse one:
///
/// | label | `a_w` (m/s²) |
/// |---|---|
/// | not uncomfortable | `a_w < 0.315` |
/// | a little uncomfortable | `0.315 ≤ a_w < 0.5` |
/// | fairly uncomfortable | `0.5 ≤ a_w < 0.8` |
/// | uncomfortable | `0.8 ≤ a_w < 1.25` |
/// | very uncomfortable | `1.25 ≤ a_w < 2` |
/// | extremely uncomfortable | `a_w ≥ 2` |
///
/// Labels are ordered from the most to the least comfortable, so `label >= Uncomfortable`
/// reads as expected. They serialise as `snake_case` identifiers
/// (`"a_little_uncomfortable"`); [`fmt::Display`] gives the standard's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ComfortLabel {
    /// `a_w < 0.315 m/s²`.
    NotUncomfortable,
    /// `0.315 ≤ a_w < 0.5 m/s²`.
    ALittleUncomfortable,
    /// `0.5 ≤ a_w < 0.8 m/s²`.
    FairlyUncomfortable,
    /// `0.8 ≤ a_w < 1.25 m/s²`.
    Uncomfortable,
    /// `1.25 ≤ a_w < 2 m/s²`.
    VeryUncomfortable,
    /// `a_w ≥ 2 m/s²`.
    ExtremelyUncomfortable,
}

impl ComfortLabel {
    /// Lower boundary of each label above the first (m/s²), in order.
    pub const BOUNDARIES_M_S2: [f64; 5] = [0.315, 0.5, 0.8, 1.25, 2.0];

    /// The label for a frequency-weighted RMS acceleration `aw` (m/s², e.g. from
    /// [`crate::weighted_rms`] with [`crate::Weighting::Wk`]).
    ///
    /// # Errors
    /// [`ComfortError::InvalidParameter`] if `aw` is NaN or negative (an RMS value cannot
    /// be); `+∞` is accepted and is extremely uncomfortable.
    pub fn from_weighted_rms(aw: f64) -> Result<Self, ComfortError> {
        if aw.is_nan() || aw < 0.0 {
            return Err(ComfortError::InvalidParameter {
                name: "weighted RMS acceleration",
                value: aw,
                reason: "must be a non-negative number of m/s²",
            });
        }
        let class = Self::BOUNDARIES_M_S2
            .iter()
            .take_while(|&&bound| aw >= bound)
            .count();
        Ok(match class {
            0 => ComfortLabel::NotUncomfortable,
            1 => ComfortLabel::ALittleUncomfortable,
            2 => ComfortLabel::FairlyUncomfortable,
            3 => ComfortLabel::Uncomfortable,
            4 => ComfortLabel::VeryUncomfortable,
            _ => ComfortLabel::ExtremelyUncomfortable,
        })
    }

    /// Every label, from the most to the least comfortable.
    pub const ALL: [ComfortLabel; 6] = [
        ComfortLabel::NotUncomfortable,
        ComfortLabel::ALittleUncomfortable,
        ComfortLabel::FairlyUncomfortable,
        ComfortLabel::Uncomfortable,
        ComfortLabel::VeryUncomfortable,
        ComfortLabel::ExtremelyUncomfortable,
    ];

    /// The `snake_case` identifier of the label (as it serialises), e.g. `a_little_uncomfortable`.
    pub fn id(&self) -> &'static str {
        match self {
            ComfortLabel::NotUncomfortable => "not_uncomfortable",
            ComfortLabel::ALittleUncomfortable => "a_little_uncomfortable",
            ComfortLabel::FairlyUncomfortable => "fairly_uncomfortable",
            ComfortLabel::Uncomfortable => "uncomfortable",
            ComfortLabel::VeryUncomfortable => "very_uncomfortable",
            ComfortLabel::ExtremelyUncomfortable => "extremely_uncomfortable",
        }
    }

    /// The label whose [`ComfortLabel::id`] is `id`.
    pub fn from_id(id: &str) -> Option<ComfortLabel> {
        Self::ALL.into_iter().find(|l| l.id() == id)
    }

    /// The words of ISO 2631-1 Annex C for this label.
    pub fn as_str(&self) -> &'static str {
        match self {
            ComfortLabel::NotUncomfortable => "not uncomfortable",
            ComfortLabel::ALittleUncomfortable => "a little uncomfortable",
            ComfortLabel::FairlyUncomfortable => "fairly uncomfortable",
            ComfortLabel::Uncomfortable => "uncomfortable",
            ComfortLabel::VeryUncomfortable => "very uncomfortable",
            ComfortLabel::ExtremelyUncomfortable => "extremely uncomfortable",
        }
    }
}

impl fmt::Display for ComfortLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
