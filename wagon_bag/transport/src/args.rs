//! The number parsers of the command-line options of `wagon_bag` and `wagon`: one per kind of
//! number, so that every option refuses bad values alike. Plain functions, text to number or a
//! message naming the value; the executables give them to clap as `value_parser`s (clap then
//! names the option in its error: `invalid value '-1' for '--busy-wait <SECONDS>': ...`). This
//! crate does not use them itself and does not depend on clap: they are here because both
//! executables depend on it.

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("`{s}` is not a finite positive number")),
    }
}

/// A finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("`{s}` is not a finite number >= 0")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_refused_naming_the_value() {
        assert_eq!(positive("1.5"), Ok(1.5));
        assert_eq!(non_negative("0"), Ok(0.0));
        for bad in ["0", "-1", "nan", "inf", "x", ""] {
            assert!(
                positive(bad).unwrap_err().contains(&format!("`{bad}`")),
                "{bad}"
            );
        }
        for bad in ["-1", "-0.001", "nan", "inf", "-inf", "x"] {
            assert!(non_negative(bad).is_err(), "{bad}");
        }
    }
}
