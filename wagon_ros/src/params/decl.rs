//! A declared parameter ([`ParamDecl`]): the one place a node writes a parameter's name, type,
//! default, unit, allowed values, description and whether it can be set at run time. The node's
//! start-up, its parameter server (`ros2 param describe`) and the docs' parameter tables
//! ([`super::table`]) all read it.

use std::sync::Arc;

use super::ParamValue;

/// A check on a parameter's value: `Err(reason)` refuses it (the reason reaches
/// `ros2 param set`).
pub type ParamCheck = Arc<dyn Fn(&ParamValue) -> Result<(), String> + Send + Sync>;

/// The values a parameter allows, checked and shown by `ros2 param describe` (the descriptor's
/// `floating_point_range`/`integer_range` and, in words, `additional_constraints`).
#[derive(Debug, Clone, PartialEq)]
pub enum Allowed {
    /// A double from `min` (excluded if `min_open`) to `max` (included; infinite: no bound).
    Double { min: f64, min_open: bool, max: f64 },
    /// An integer in `min..=max`.
    Integer { min: i64, max: i64 },
    /// One of these strings.
    OneOf(Vec<String>),
}

impl Allowed {
    /// A double > 0.
    pub fn positive() -> Allowed {
        Allowed::Double {
            min: 0.0,
            min_open: true,
            max: f64::INFINITY,
        }
    }

    /// A double >= 0.
    pub fn non_negative() -> Allowed {
        Allowed::Double {
            min: 0.0,
            min_open: false,
            max: f64::INFINITY,
        }
    }

    /// One of `values`.
    pub fn one_of(values: &[&str]) -> Allowed {
        Allowed::OneOf(values.iter().map(|v| v.to_string()).collect())
    }

    /// In words, as in the refusals: `a finite double > 0`, `one of a, b`.
    pub fn text(&self) -> String {
        match self {
            Allowed::Double { min, min_open, max } => {
                let lo = if *min_open { ">" } else { ">=" };
                if max.is_finite() {
                    format!("a finite double {lo} {min} and <= {max}")
                } else {
                    format!("a finite double {lo} {min}")
                }
            }
            Allowed::Integer { min, max } if *max == i64::MAX => format!("an integer >= {min}"),
            Allowed::Integer { min, max } => format!("an integer in {min}..={max}"),
            Allowed::OneOf(values) => format!("one of {}", values.join(", ")),
        }
    }

    fn admits(&self, v: &ParamValue) -> bool {
        match (self, v) {
            (Allowed::Double { min, min_open, max }, ParamValue::Double(x)) => {
                x.is_finite() && (if *min_open { x > min } else { x >= min }) && x <= max
            }
            (Allowed::Integer { min, max }, ParamValue::Integer(i)) => (min..=max).contains(&i),
            (Allowed::OneOf(values), ParamValue::String(s)) => values.contains(s),
            _ => false,
        }
    }
}

/// A declared parameter: name, default (which fixes its type), description, optional allowed
/// values and check. Doubles (and double arrays) must be finite, whatever else is declared.
#[derive(Clone)]
pub struct ParamDecl {
    pub name: String,
    pub default: ParamValue,
    /// SI unit of the value (`s`, `N·s/m`); empty for a word, a count or a ratio.
    pub unit: &'static str,
    pub description: String,
    /// Read at start only: `ros2 param set` is refused, and `describe` says `read_only`.
    pub read_only: bool,
    pub allowed: Option<Allowed>,
    /// What [`ParamDecl::check`] allows, in words (for `ros2 param describe`).
    pub constraint: Option<String>,
    pub check: Option<ParamCheck>,
}

impl std::fmt::Debug for ParamDecl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamDecl")
            .field("name", &self.name)
            .field("default", &self.default)
            .field("unit", &self.unit)
            .field("description", &self.description)
            .field("read_only", &self.read_only)
            .field("check", &self.check.is_some())
            .finish()
    }
}

impl ParamDecl {
    pub fn new(
        name: impl Into<String>,
        default: impl Into<ParamValue>,
        description: impl Into<String>,
    ) -> ParamDecl {
        ParamDecl {
            name: name.into(),
            default: default.into(),
            unit: "",
            description: description.into(),
            read_only: false,
            allowed: None,
            constraint: None,
            check: None,
        }
    }

    /// The SI unit of the value.
    pub fn unit(mut self, unit: &'static str) -> ParamDecl {
        self.unit = unit;
        self
    }

    /// The node reads it at start only, so it cannot be set while the node runs.
    pub fn read_only(mut self) -> ParamDecl {
        self.read_only = true;
        self
    }

    /// Adds a value check (applied to the default, to overrides and to every remote set).
    pub fn check(
        mut self,
        check: impl Fn(&ParamValue) -> Result<(), String> + Send + Sync + 'static,
    ) -> ParamDecl {
        self.check = Some(Arc::new(check));
        self
    }

    /// The values allowed (checked as [`ParamDecl::check`] is, and described).
    pub fn allow(mut self, allowed: Allowed) -> ParamDecl {
        self.allowed = Some(allowed);
        self
    }

    /// Says in words what the check allows (for `ros2 param describe`).
    pub fn constraint(mut self, text: impl Into<String>) -> ParamDecl {
        self.constraint = Some(text.into());
        self
    }

    /// What the parameter allows, in words (`additional_constraints` of its descriptor).
    pub fn constraint_text(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        match (&self.allowed, &self.default) {
            (Some(a), _) => parts.push(a.text()),
            (None, ParamValue::Double(_)) => parts.push("a finite double".into()),
            (None, ParamValue::DoubleArray(_)) => parts.push("finite doubles".into()),
            _ => {}
        }
        parts.extend(self.constraint.clone());
        parts.join("; ")
    }

    /// Type and check of a candidate value.
    pub fn validate(&self, value: &ParamValue) -> Result<(), String> {
        if !value.same_type(&self.default) {
            let hint = match (&self.default, value) {
                (ParamValue::Double(_), ParamValue::Integer(i)) => {
                    format!(" (write {i}.0 for a double)")
                }
                _ => String::new(),
            };
            return Err(format!(
                "parameter '{}' is of type {}, not {} ({value}){hint}",
                self.name,
                self.default.type_name(),
                value.type_name()
            ));
        }
        let finite = match value {
            ParamValue::Double(x) => x.is_finite(),
            ParamValue::DoubleArray(a) => a.iter().all(|x| x.is_finite()),
            _ => true,
        };
        let admitted = self.allowed.as_ref().is_none_or(|a| a.admits(value));
        if !finite || !admitted {
            return Err(format!(
                "parameter '{}' must be {}, not {value}",
                self.name,
                self.constraint_text()
            ));
        }
        match &self.check {
            Some(c) => c(value).map_err(|reason| format!("parameter '{}': {reason}", self.name)),
            None => Ok(()),
        }
    }
}
