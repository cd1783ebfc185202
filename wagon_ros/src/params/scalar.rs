//! Scalars and arrays typed as rcl_yaml_param_parser types them: the values of `-p name:=value`
//! ([`parse_param_value`]) and of params files.

use super::value::ParamValue;

const TRUE_WORDS: &[&str] = &[
    "Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON",
];
const FALSE_WORDS: &[&str] = &[
    "N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF",
];

/// A scalar before it is typed.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Scalar {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
}

/// strtol(…, 0): optional sign, then `0x` hex, leading-`0` octal, or decimal; all of it.
fn parse_c_integer(s: &str) -> Option<i64> {
    let (neg, body) = match s.as_bytes().first()? {
        b'-' => (true, &s[1..]),
        b'+' => (false, &s[1..]),
        _ => (false, s),
    };
    let (radix, digits) = if let Some(h) = body.strip_prefix("0x").or(body.strip_prefix("0X")) {
        (16, h)
    } else if body.len() > 1 && body.starts_with('0') {
        (8, &body[1..])
    } else {
        (10, body)
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    let magnitude = i128::from_str_radix(digits, radix).ok()?;
    let v = if neg { -magnitude } else { magnitude };
    i64::try_from(v).ok() // out of range: strtol sets ERANGE and rcl moves on
}

/// strtod: decimal floats, exponents, `inf`/`infinity`/`nan`, plus YAML's `.inf`/`.nan`.
fn parse_c_double(s: &str) -> Option<f64> {
    let yaml_special = [
        ".nan", ".NaN", ".NAN", ".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF", "-.inf",
        "-.Inf", "-.INF",
    ];
    if yaml_special.contains(&s) {
        let neg = s.starts_with('-');
        let v = if s.to_ascii_lowercase().contains("nan") {
            f64::NAN
        } else {
            f64::INFINITY
        };
        return Some(if neg { -v } else { v });
    }
    let body = s.trim_start_matches(['+', '-']);
    if body.is_empty() || s.len() - body.len() > 1 {
        return None;
    }
    let lower = body.to_ascii_lowercase();
    if lower == "inf" || lower == "infinity" || lower == "nan" {
        return s.parse::<f64>().ok();
    }
    // Rust's f64 grammar is strtod's decimal grammar (no hex floats) minus nothing we need.
    if !body.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
        return None;
    }
    let v: f64 = s.parse().ok()?;
    // strtod sets ERANGE on overflow; rcl then treats the text as a string.
    if v.is_infinite() {
        return None;
    }
    Some(v)
}

/// Types a plain (unquoted) scalar as rcl does: bool words, then integer, then double, else
/// string.
fn type_plain_scalar(s: &str) -> Scalar {
    if TRUE_WORDS.contains(&s) {
        Scalar::Bool(true)
    } else if FALSE_WORDS.contains(&s) {
        Scalar::Bool(false)
    } else if let Some(i) = parse_c_integer(s) {
        Scalar::Integer(i)
    } else if let Some(d) = parse_c_double(s) {
        Scalar::Double(d)
    } else {
        Scalar::String(s.to_string())
    }
}

/// Builds an array value; all elements must have one type, as in rcl.
pub(super) fn array_from_scalars(items: Vec<Scalar>) -> Result<ParamValue, String> {
    let Some(first) = items.first() else {
        return Err("an empty array has no type; ROS 2 parameters need one".to_string());
    };
    macro_rules! collect {
        ($variant:ident, $out:ident, $kind:literal) => {{
            let mut v = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                match item {
                    Scalar::$variant(x) => v.push(x.clone()),
                    other => {
                        return Err(format!(
                            "array elements must all be of one type: element 0 is {}, element {i} ({}) is not",
                            $kind,
                            scalar_text(other)
                        ))
                    }
                }
            }
            ParamValue::$out(v)
        }};
    }
    Ok(match first {
        Scalar::Bool(_) => collect!(Bool, BoolArray, "a boolean"),
        Scalar::Integer(_) => collect!(Integer, IntegerArray, "an integer"),
        Scalar::Double(_) => collect!(Double, DoubleArray, "a double"),
        Scalar::String(_) => collect!(String, StringArray, "a string"),
    })
}

fn scalar_text(s: &Scalar) -> String {
    match s {
        Scalar::Bool(b) => b.to_string(),
        Scalar::Integer(i) => i.to_string(),
        Scalar::Double(d) => format!("{d:?}"),
        Scalar::String(s) => format!("{s:?}"),
    }
}

pub(super) fn scalar_value(s: Scalar) -> ParamValue {
    match s {
        Scalar::Bool(b) => ParamValue::Bool(b),
        Scalar::Integer(i) => ParamValue::Integer(i),
        Scalar::Double(d) => ParamValue::Double(d),
        Scalar::String(s) => ParamValue::String(s),
    }
}

/// Reads one quoted YAML scalar starting at `s[0]` (`'` or `"`); returns it and the rest.
fn read_quoted(s: &str) -> Result<(String, &str), String> {
    let quote = s.chars().next().unwrap();
    let mut out = String::new();
    let mut chars = s[1..].char_indices();
    while let Some((i, c)) = chars.next() {
        if c == quote {
            if quote == '\'' && s[1 + i + 1..].starts_with('\'') {
                out.push('\''); // '' is an escaped ' in single quotes
                chars.next();
                continue;
            }
            return Ok((out, &s[1 + i + 1..]));
        }
        if quote == '"' && c == '\\' {
            match chars.next() {
                Some((_, 'n')) => out.push('\n'),
                Some((_, 't')) => out.push('\t'),
                Some((_, '\\')) => out.push('\\'),
                Some((_, '"')) => out.push('"'),
                Some((_, '/')) => out.push('/'),
                Some((_, other)) => return Err(format!("unsupported escape \\{other}")),
                None => break,
            }
            continue;
        }
        out.push(c);
    }
    Err(format!("unterminated {quote}-quoted string"))
}

/// Parses one scalar of a `-p` value or flow sequence: quoted → string, else typed like rcl.
fn parse_cli_scalar(text: &str) -> Result<Scalar, String> {
    let t = text.trim();
    if t.starts_with('\'') || t.starts_with('"') {
        let (s, rest) = read_quoted(t)?;
        if !rest.trim().is_empty() {
            return Err(format!(
                "unexpected text after quoted string: {:?}",
                rest.trim()
            ));
        }
        return Ok(Scalar::String(s));
    }
    if t.is_empty() {
        return Err("no value".to_string());
    }
    Ok(type_plain_scalar(t))
}

/// Parses the value of `-p name:=value` as rcl does (`rcl_parse_yaml_value`): `true`/`yes`/`on`
/// (and their false forms) are booleans, `1` (also `0x1f`, `017` octal) an integer, `1.0`,
/// `1e3`, `.inf` doubles, `'1'` or `"1"` strings, `[1, 2]` arrays of one element type,
/// anything else a string.
pub fn parse_param_value(text: &str) -> Result<ParamValue, String> {
    let t = text.trim();
    if let Some(inner) = t.strip_prefix('[') {
        let Some(inner) = inner.strip_suffix(']') else {
            return Err(format!("array {t:?} has no closing ']'"));
        };
        let mut items = Vec::new();
        let mut rest = inner.trim();
        if rest.is_empty() {
            return array_from_scalars(items);
        }
        loop {
            let (item, after) = if rest.starts_with('\'') || rest.starts_with('"') {
                let (s, after) = read_quoted(rest)?;
                (Scalar::String(s), after.trim_start())
            } else {
                if rest.starts_with('[') || rest.starts_with('{') {
                    return Err("nested arrays and maps are not parameter values".to_string());
                }
                let end = rest.find(',').unwrap_or(rest.len());
                (parse_cli_scalar(&rest[..end])?, &rest[end..])
            };
            items.push(item);
            if after.is_empty() {
                break;
            }
            let Some(next) = after.strip_prefix(',') else {
                return Err(format!("expected ',' in array before {after:?}"));
            };
            rest = next.trim_start();
            if rest.is_empty() {
                break; // trailing comma, as YAML allows
            }
        }
        return array_from_scalars(items);
    }
    if t.starts_with('{') {
        return Err("a map is not a parameter value (use name.sub:=value)".to_string());
    }
    parse_cli_scalar(t).map(scalar_value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_values_are_typed_like_rcl() {
        use ParamValue::*;
        assert_eq!(parse_param_value("1").unwrap(), Integer(1));
        assert_eq!(parse_param_value("-42").unwrap(), Integer(-42));
        assert_eq!(parse_param_value("0x1f").unwrap(), Integer(31));
        assert_eq!(parse_param_value("017").unwrap(), Integer(15));
        assert_eq!(parse_param_value("1.0").unwrap(), Double(1.0));
        assert_eq!(parse_param_value("1e3").unwrap(), Double(1000.0));
        assert_eq!(parse_param_value("-2.5e-3").unwrap(), Double(-0.0025));
        assert_eq!(parse_param_value(".5").unwrap(), Double(0.5));
        assert_eq!(
            parse_param_value("-.inf").unwrap(),
            Double(f64::NEG_INFINITY)
        );
        assert!(parse_param_value(".nan")
            .unwrap()
            .as_f64()
            .unwrap()
            .is_nan());
        assert_eq!(parse_param_value("true").unwrap(), Bool(true));
        assert_eq!(parse_param_value("False").unwrap(), Bool(false));
        assert_eq!(parse_param_value("yes").unwrap(), Bool(true));
        assert_eq!(parse_param_value("off").unwrap(), Bool(false));
        assert_eq!(parse_param_value("paper").unwrap(), String("paper".into()));
        assert_eq!(parse_param_value("1.0.0").unwrap(), String("1.0.0".into()));
        assert_eq!(parse_param_value("'1'").unwrap(), String("1".into()));
        assert_eq!(
            parse_param_value("\"true\"").unwrap(),
            String("true".into())
        );
        assert_eq!(parse_param_value("'it''s'").unwrap(), String("it's".into()));
        assert_eq!(
            parse_param_value("/tmp/a b").unwrap(),
            String("/tmp/a b".into())
        );
        assert_eq!(
            parse_param_value("99999999999999999999").unwrap(),
            Double(1e20),
            "an integer too big for i64 is a double, as with strtol/strtod"
        );
        assert!(parse_param_value("").is_err());
    }

    #[test]
    fn cli_arrays() {
        use ParamValue::*;
        assert_eq!(
            parse_param_value("[1, 2, 3]").unwrap(),
            IntegerArray(vec![1, 2, 3])
        );
        assert_eq!(
            parse_param_value("[1.5,2.0]").unwrap(),
            DoubleArray(vec![1.5, 2.0])
        );
        assert_eq!(
            parse_param_value("[true, no]").unwrap(),
            BoolArray(vec![true, false])
        );
        assert_eq!(
            parse_param_value("[wheel_11, 'a, b', \"1\"]").unwrap(),
            StringArray(vec!["wheel_11".into(), "a, b".into(), "1".into()])
        );
        let e = parse_param_value("[1, 2.5]").unwrap_err();
        assert!(e.contains("one type") && e.contains("2.5"), "{e}");
        assert!(parse_param_value("[]").unwrap_err().contains("empty array"));
        assert!(parse_param_value("[1, 2").is_err());
        assert!(parse_param_value("[[1], [2]]").is_err());
        assert!(parse_param_value("{a: 1}").is_err());
    }
}
