//! Units of measure: parsing unit names, SI normalisation and the dimension algebra.
//!
//! A dimension is a vector of exponents over length, time and angle, so products and
//! quotients of units stay exact (`m/s` times dimensionless is `m/s`). Angles are kept as a
//! dimension of their own so that `deg` cannot silently pass for a dimensionless weight.

use std::fmt;

/// Exponents of metre, second and radian.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Dim {
    pub length: i8,
    pub time: i8,
    pub angle: i8,
}

impl Dim {
    pub const NONE: Dim = Dim {
        length: 0,
        time: 0,
        angle: 0,
    };
    pub const LENGTH: Dim = Dim {
        length: 1,
        time: 0,
        angle: 0,
    };
    pub const TIME: Dim = Dim {
        length: 0,
        time: 1,
        angle: 0,
    };
    pub const SPEED: Dim = Dim {
        length: 1,
        time: -1,
        angle: 0,
    };
    pub const ANGLE: Dim = Dim {
        length: 0,
        time: 0,
        angle: 1,
    };

    /// The dimension of a product.
    pub fn times(self, other: Dim) -> Dim {
        Dim {
            length: self.length + other.length,
            time: self.time + other.time,
            angle: self.angle + other.angle,
        }
    }
    /// The dimension of a quotient.
    pub fn per(self, other: Dim) -> Dim {
        Dim {
            length: self.length - other.length,
            time: self.time - other.time,
            angle: self.angle - other.angle,
        }
    }
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }
}

impl From<crate::nodes::Unit> for Dim {
    fn from(u: crate::nodes::Unit) -> Dim {
        use crate::nodes::Unit;
        match u {
            Unit::None => Dim::NONE,
            Unit::Length => Dim::LENGTH,
            Unit::Time => Dim::TIME,
            Unit::Speed => Dim::SPEED,
            Unit::Angle => Dim::ANGLE,
        }
    }
}

impl fmt::Display for Dim {
    /// SI spelling: `dimensionless`, `m`, `s`, `m/s`, `rad`, `m·s` ...
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_none() {
            return f.write_str("dimensionless");
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (sym, e) in [("m", self.length), ("s", self.time), ("rad", self.angle)] {
            let part = |e: i8| {
                if e.abs() == 1 {
                    sym.to_string()
                } else {
                    format!("{sym}^{}", e.abs())
                }
            };
            if e > 0 {
                num.push(part(e));
            } else if e < 0 {
                den.push(part(e));
            }
        }
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("·")
        };
        if den.is_empty() {
            f.write_str(&num)
        } else {
            write!(f, "{num}/{}", den.join("·"))
        }
    }
}

/// A unit as written in the source: its dimension and the factor to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub dim: Dim,
    /// Multiply a value in this unit by `scale` to get SI.
    pub scale: f64,
}

impl Unit {
    /// Parses a unit name of the language: `m`, `cm`, `mm`, `s`, `ms`, `m/s`, `cm/s`, `mm/s`,
    /// `deg`, `rad`.
    pub fn parse(name: &str) -> Option<Unit> {
        let (dim, scale) = match name.trim() {
            "m" => (Dim::LENGTH, 1.0),
            "cm" => (Dim::LENGTH, 0.01),
            "mm" => (Dim::LENGTH, 0.001),
            "s" => (Dim::TIME, 1.0),
            "ms" => (Dim::TIME, 0.001),
            "m/s" => (Dim::SPEED, 1.0),
            "cm/s" => (Dim::SPEED, 0.01),
            "mm/s" => (Dim::SPEED, 0.001),
            "deg" => (Dim::ANGLE, std::f64::consts::PI / 180.0),
            "rad" => (Dim::ANGLE, 1.0),
            _ => return None,
        };
        Some(Unit { dim, scale })
    }
    /// The unit names the language knows, for did-you-mean.
    pub const NAMES: [&'static str; 10] = [
        "m", "cm", "mm", "s", "ms", "m/s", "cm/s", "mm/s", "deg", "rad",
    ];
}

/// A value normalised to SI, with its dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    pub value: f64,
    pub dim: Dim,
}

impl Quantity {
    pub fn new(value: f64, dim: Dim) -> Quantity {
        Quantity { value, dim }
    }
    pub fn plain(value: f64) -> Quantity {
        Quantity::new(value, Dim::NONE)
    }
    /// A number with an optional unit name, normalised to SI.
    pub fn with_unit(value: f64, unit: Option<&str>) -> Result<Quantity, String> {
        // NOTE: the simulator's numbers are 32-bit floats; beyond their range a value is
        // infinite there, as a literal would be (`limit-exceeded` in the source).
        if !value.is_finite() || value.abs() > f32::MAX as f64 {
            return Err(format!(
                "`{value}` is not a finite 32-bit number (the magnitude is at most 3.4e38)"
            ));
        }
        match unit {
            None => Ok(Quantity::plain(value)),
            Some(u) => {
                let unit = Unit::parse(u).ok_or_else(|| format!("unknown unit `{u}`"))?;
                Ok(Quantity::new(value * unit.scale, unit.dim))
            }
        }
    }
    /// Parses `0.3`, `-0.5 m/s`, `4s`, `10 deg`: the form overrides take on the command line
    /// and in experiment files.
    pub fn parse(text: &str) -> Result<Quantity, String> {
        let text = text.trim();
        let split = text
            .char_indices()
            .find(|&(i, c)| {
                c.is_ascii_alphabetic() && !(matches!(c, 'e' | 'E') && is_exponent(text, i))
            })
            .map_or(text.len(), |(i, _)| i);
        let (num, unit) = text.split_at(split);
        let value: f64 = num
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not a number with an optional unit"))?;
        let unit = unit.trim();
        Quantity::with_unit(value, (!unit.is_empty()).then_some(unit))
    }
}

/// Whether the `e` at byte `i` is an exponent marker (`1e-3`), not the start of a unit.
fn is_exponent(text: &str, i: usize) -> bool {
    let before = text[..i]
        .chars()
        .last()
        .is_some_and(|c| c.is_ascii_digit() || c == '.');
    let after = text[i + 1..]
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '+');
    before && after
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.dim.is_none() {
            write!(f, "{}", self.value)
        } else {
            write!(f, "{} {}", self.value, self.dim)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_normalise_to_si() {
        let q = Quantity::with_unit(5.0, Some("cm")).unwrap();
        assert!((q.value - 0.05).abs() < 1e-12);
        assert_eq!(q.dim, Dim::LENGTH);
        let q = Quantity::with_unit(90.0, Some("deg")).unwrap();
        assert!((q.value - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(Quantity::with_unit(1.0, Some("km")).is_err());
    }

    #[test]
    fn dimension_algebra_and_display() {
        assert_eq!(Dim::NONE.times(Dim::SPEED), Dim::SPEED);
        assert_eq!(Dim::LENGTH.per(Dim::TIME), Dim::SPEED);
        assert_eq!(Dim::SPEED.to_string(), "m/s");
        assert_eq!(Dim::NONE.to_string(), "dimensionless");
        assert_eq!(Dim::TIME.per(Dim::LENGTH).to_string(), "s/m");
        assert_eq!(Dim::LENGTH.times(Dim::LENGTH).to_string(), "m^2");
    }

    #[test]
    fn parses_override_quantities() {
        assert_eq!(
            Quantity::parse("-0.5 m/s").unwrap(),
            Quantity::new(-0.5, Dim::SPEED)
        );
        assert_eq!(
            Quantity::parse("4s").unwrap(),
            Quantity::new(4.0, Dim::TIME)
        );
        assert_eq!(Quantity::parse("1e-3").unwrap(), Quantity::plain(1e-3));
        assert_eq!(
            Quantity::parse("2e-1 m").unwrap(),
            Quantity::new(0.2, Dim::LENGTH)
        );
        assert!(Quantity::parse("fast").is_err());
        assert!(Quantity::parse("1 furlong").is_err());
        assert_eq!(
            Quantity::parse("10 cm/s").unwrap(),
            Quantity::new(0.1, Dim::SPEED)
        );
        // Finite in f64, infinite in the simulator's f32.
        assert!(Quantity::parse("1e39").is_err());
        assert!(Quantity::parse("-1e300 m").is_err());
        assert!(Quantity::parse("3e38").is_ok());
    }
}
