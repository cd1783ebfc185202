//! [`ParamValue`]: a parameter value of one of the ROS 2 parameter types, and its conversions
//! (from Rust values, to and from ros2-client's `ParameterValue`).

use std::fmt;

/// A parameter value: the ROS 2 parameter types (`rcl_interfaces/msg/ParameterType`) except
/// NOT_SET.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
    ByteArray(Vec<u8>),
    BoolArray(Vec<bool>),
    IntegerArray(Vec<i64>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The type's name as `ros2 param` prints it (`"double"`, `"integer array"`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "boolean",
            ParamValue::Integer(_) => "integer",
            ParamValue::Double(_) => "double",
            ParamValue::String(_) => "string",
            ParamValue::ByteArray(_) => "byte array",
            ParamValue::BoolArray(_) => "boolean array",
            ParamValue::IntegerArray(_) => "integer array",
            ParamValue::DoubleArray(_) => "double array",
            ParamValue::StringArray(_) => "string array",
        }
    }

    /// Whether both values have the same ROS parameter type.
    pub fn same_type(&self, other: &ParamValue) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        }
    }

    pub fn as_i64(&self) -> Option<i64> {
        match self {
            ParamValue::Integer(i) => Some(*i),
            _ => None,
        }
    }

    /// A double (integers are not converted: ROS keeps the types apart).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Double(d) => Some(*d),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            ParamValue::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_f64_array(&self) -> Option<&[f64]> {
        match self {
            ParamValue::DoubleArray(a) => Some(a),
            _ => None,
        }
    }

    pub fn as_i64_array(&self) -> Option<&[i64]> {
        match self {
            ParamValue::IntegerArray(a) => Some(a),
            _ => None,
        }
    }

    pub fn as_string_array(&self) -> Option<&[String]> {
        match self {
            ParamValue::StringArray(a) => Some(a),
            _ => None,
        }
    }
}

impl fmt::Display for ParamValue {
    /// YAML-like: `true`, `3`, `2.5`, `text`, `[1, 2]`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn list<T: fmt::Debug>(f: &mut fmt::Formatter<'_>, items: &[T]) -> fmt::Result {
            write!(f, "[")?;
            for (i, x) in items.iter().enumerate() {
                if i > 0 {
                    write!(f, ", ")?;
                }
                write!(f, "{x:?}")?;
            }
            write!(f, "]")
        }
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d:?}"),
            ParamValue::String(s) => write!(f, "{s}"),
            ParamValue::ByteArray(a) => list(f, a),
            ParamValue::BoolArray(a) => list(f, a),
            ParamValue::IntegerArray(a) => list(f, a),
            ParamValue::DoubleArray(a) => list(f, a),
            ParamValue::StringArray(a) => list(f, a),
        }
    }
}

impl From<bool> for ParamValue {
    fn from(v: bool) -> Self {
        ParamValue::Bool(v)
    }
}
impl From<i64> for ParamValue {
    fn from(v: i64) -> Self {
        ParamValue::Integer(v)
    }
}
impl From<f64> for ParamValue {
    fn from(v: f64) -> Self {
        ParamValue::Double(v)
    }
}
impl From<&str> for ParamValue {
    fn from(v: &str) -> Self {
        ParamValue::String(v.to_string())
    }
}
impl From<String> for ParamValue {
    fn from(v: String) -> Self {
        ParamValue::String(v)
    }
}
impl From<Vec<bool>> for ParamValue {
    fn from(v: Vec<bool>) -> Self {
        ParamValue::BoolArray(v)
    }
}
impl From<Vec<i64>> for ParamValue {
    fn from(v: Vec<i64>) -> Self {
        ParamValue::IntegerArray(v)
    }
}
impl From<Vec<f64>> for ParamValue {
    fn from(v: Vec<f64>) -> Self {
        ParamValue::DoubleArray(v)
    }
}
impl From<Vec<String>> for ParamValue {
    fn from(v: Vec<String>) -> Self {
        ParamValue::StringArray(v)
    }
}

impl From<ParamValue> for ros2_client::ParameterValue {
    fn from(v: ParamValue) -> Self {
        use ros2_client::ParameterValue as P;
        match v {
            ParamValue::Bool(b) => P::Boolean(b),
            ParamValue::Integer(i) => P::Integer(i),
            ParamValue::Double(d) => P::Double(d),
            ParamValue::String(s) => P::String(s),
            ParamValue::ByteArray(a) => P::ByteArray(a),
            ParamValue::BoolArray(a) => P::BooleanArray(a),
            ParamValue::IntegerArray(a) => P::IntegerArray(a),
            ParamValue::DoubleArray(a) => P::DoubleArray(a),
            ParamValue::StringArray(a) => P::StringArray(a),
        }
    }
}

impl TryFrom<ros2_client::ParameterValue> for ParamValue {
    type Error = String;
    /// Fails only for `NotSet`.
    fn try_from(v: ros2_client::ParameterValue) -> Result<Self, String> {
        use ros2_client::ParameterValue as P;
        Ok(match v {
            P::NotSet => return Err("parameter value is not set".to_string()),
            P::Boolean(b) => ParamValue::Bool(b),
            P::Integer(i) => ParamValue::Integer(i),
            P::Double(d) => ParamValue::Double(d),
            P::String(s) => ParamValue::String(s),
            P::ByteArray(a) => ParamValue::ByteArray(a),
            P::BooleanArray(a) => ParamValue::BoolArray(a),
            P::IntegerArray(a) => ParamValue::IntegerArray(a),
            P::DoubleArray(a) => ParamValue::DoubleArray(a),
            P::StringArray(a) => ParamValue::StringArray(a),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros2_client_conversion_round_trips() {
        for v in [
            ParamValue::Bool(true),
            ParamValue::Integer(3),
            ParamValue::Double(2.5),
            ParamValue::String("s".into()),
            ParamValue::DoubleArray(vec![1.0]),
            ParamValue::StringArray(vec!["a".into()]),
        ] {
            let r: ros2_client::ParameterValue = v.clone().into();
            assert_eq!(ParamValue::try_from(r).unwrap(), v);
        }
        assert!(ParamValue::try_from(ros2_client::ParameterValue::NotSet).is_err());
        assert_eq!(
            ParamValue::DoubleArray(vec![1.0, 2.5]).to_string(),
            "[1.0, 2.5]"
        );
        assert_eq!(ParamValue::Double(3.0).to_string(), "3.0");
    }
}
