//! Case-file numbers with optional units: `pitch = 4.0` (the key's documented unit) or
//! `pitch = "4 deg"`, `dt = "12.5 ms"`. A unit of the wrong dimension is an error naming the key.

use serde::Deserialize;

/// A number, or a string `"<number> <unit>"`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Quantity {
    Number(f64),
    Text(String),
}

/// What a key measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    Length,
    Angle,
    Time,
    AngularVelocity,
    Frequency,
    Dimensionless,
}

impl Dimension {
    fn units(self) -> &'static [(&'static str, f64)] {
        match self {
            Dimension::Length => &[("m", 1.0), ("mm", 1e-3), ("cm", 1e-2), ("km", 1e3)],
            Dimension::Angle => &[("rad", 1.0), ("deg", std::f64::consts::PI / 180.0)],
            Dimension::Time => &[("s", 1.0), ("ms", 1e-3), ("min", 60.0), ("h", 3600.0)],
            Dimension::AngularVelocity => &[
                ("rad/s", 1.0),
                ("rpm", std::f64::consts::PI / 30.0),
                ("deg/s", std::f64::consts::PI / 180.0),
            ],
            Dimension::Frequency => &[("Hz", 1.0), ("rad/s", 0.5 / std::f64::consts::PI)],
            Dimension::Dimensionless => &[("-", 1.0)],
        }
    }
    fn name(self) -> &'static str {
        match self {
            Dimension::Length => "a length",
            Dimension::Angle => "an angle",
            Dimension::Time => "a time",
            Dimension::AngularVelocity => "an angular velocity",
            Dimension::Frequency => "a frequency",
            Dimension::Dimensionless => "a pure number",
        }
    }
}

impl Quantity {
    /// The value in SI units; a bare number is in `default_unit`. Errors say what was expected.
    pub fn to_si(&self, dim: Dimension, default_unit: &str) -> Result<f64, String> {
        let factor = |u: &str| dim.units().iter().find(|(n, _)| *n == u).map(|(_, f)| *f);
        let (value, unit) = match self {
            Quantity::Number(v) => (*v, default_unit.to_string()),
            Quantity::Text(s) => {
                let s = s.trim();
                let split = s.find(|c: char| c.is_whitespace()).unwrap_or(s.len());
                let (num, unit) = s.split_at(split);
                let v: f64 = num.parse().map_err(|_| {
                    format!("`{s}` is not a number followed by a unit (e.g. \"4 {default_unit}\")")
                })?;
                let unit = unit.trim();
                (
                    v,
                    if unit.is_empty() {
                        default_unit.to_string()
                    } else {
                        unit.to_string()
                    },
                )
            }
        };
        if !value.is_finite() {
            return Err(format!("{value} is not a finite number"));
        }
        let f = factor(&unit).ok_or_else(|| {
            format!(
                "unit `{unit}` is not {}: expected one of {}",
                dim.name(),
                dim.units()
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        Ok(value * f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_take_the_default_unit_and_strings_their_own() {
        assert_eq!(
            Quantity::Number(4.0)
                .to_si(Dimension::Angle, "rad")
                .unwrap(),
            4.0
        );
        let d = Quantity::Number(180.0)
            .to_si(Dimension::Angle, "deg")
            .unwrap();
        assert!((d - std::f64::consts::PI).abs() < 1e-15);
        assert!(
            (Quantity::Text("12.5 ms".into())
                .to_si(Dimension::Time, "s")
                .unwrap()
                - 0.0125)
                .abs()
                < 1e-15
        );
    }

    #[test]
    fn wrong_dimension_and_nan_are_refused() {
        let e = Quantity::Text("4 m".into())
            .to_si(Dimension::Angle, "deg")
            .unwrap_err();
        assert!(e.contains("not an angle") && e.contains("deg"), "{e}");
        assert!(
            Quantity::Number(f64::NAN)
                .to_si(Dimension::Length, "m")
                .is_err()
        );
        assert!(
            Quantity::Text("four deg".into())
                .to_si(Dimension::Angle, "deg")
                .is_err()
        );
    }
}
