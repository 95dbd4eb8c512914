//! Universal File Format dataset 58 (function at a nodal degree of freedom), ASCII.
//!
//! Each dataset is a block of text: the delimiter `    -1`, the dataset number `    58`, five
//! 80-character ID lines, then records 6 to 11 and the data, and the delimiter again:
//!
//! | record | fields (Fortran formats) |
//! |---|---|
//! | 6 | function type, function id, version, load case (`I5,I10,I5,I10`), response entity name, node, direction (`1X,A10,I10,I4`), reference entity name, node, direction (`1X,A10,I10,I4`) |
//! | 7 | ordinate data type, number of points, abscissa spacing (1 even, 0 uneven), abscissa minimum, increment, z-axis value (`3I10,3E13.5`) |
//! | 8-11 | abscissa, ordinate (or numerator), ordinate denominator, z axis: specific data type, length, force and temperature unit exponents, label, units label (`I10,3I5,2(1X,A20)`) |
//! | 12 | data: double precision, even spacing `4E20.12` (real values, or real and imaginary parts); uneven spacing `2(E13.5,E20.12)` (real) or `E13.5,2E20.12` (complex) |
//!
//! Codes used here: function types 1 (time response), 5 (transmissibility), 27 (order
//! function); ordinate data types 4 (real, double) and 6 (complex, double); specific data
//! types 0 (unknown), 9 (reaction force), 12 (acceleration), 13 (excitation force), 17
//! (time), 18 (frequency), 19 (rpm). The unit exponents are those of length and force in the
//! quantity (acceleration: length 1; force: force 1), SI units.
//!
//! The format keeps an abscissa to 6 significant digits (`E13.5`): an evenly spaced abscissa
//! is written as its minimum and increment when both survive that exactly, otherwise every
//! abscissa value is written with its ordinate. Ordinates keep 13 significant digits.

use std::fmt::Write as _;

use crate::tmm::C64;

/// Record 6, field 1: what the function is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FunctionType {
    /// 1: a time response.
    TimeResponse,
    /// 5: a transmissibility.
    Transmissibility,
    /// 27: an order function.
    OrderFunction,
}

impl FunctionType {
    /// The code.
    pub fn code(self) -> i32 {
        match self {
            FunctionType::TimeResponse => 1,
            FunctionType::Transmissibility => 5,
            FunctionType::OrderFunction => 27,
        }
    }
}

/// Records 8 to 11, field 1: what an axis holds, with its unit exponents and labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisQuantity {
    /// 0: nothing (an unused denominator or z axis).
    None,
    /// 9: a reaction force, N.
    ReactionForce,
    /// 12: an acceleration, m/s^2.
    Acceleration,
    /// 13: an excitation force, N.
    ExcitationForce,
    /// 17: time, s.
    Time,
    /// 18: frequency, Hz.
    Frequency,
    /// 19: crank speed, rpm.
    Rpm,
}

impl AxisQuantity {
    /// `(specific data type, length exponent, force exponent, label, units label)`.
    fn record(self) -> (i32, i32, i32, &'static str, &'static str) {
        match self {
            AxisQuantity::None => (0, 0, 0, "NONE", "NONE"),
            AxisQuantity::ReactionForce => (9, 0, 1, "Reaction force", "N"),
            AxisQuantity::Acceleration => (12, 1, 0, "Acceleration", "m/s^2"),
            AxisQuantity::ExcitationForce => (13, 0, 1, "Excitation force", "N"),
            AxisQuantity::Time => (17, 0, 0, "Time", "s"),
            AxisQuantity::Frequency => (18, 0, 0, "Frequency", "Hz"),
            AxisQuantity::Rpm => (19, 0, 0, "Crank speed", "rpm"),
        }
    }
}

/// A degree of freedom: entity name (at most 10 characters are kept), node, direction
/// (1, 2, 3 for +X, +Y, +Z; negative for minus; 0 for a scalar).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dof {
    /// The entity name (a mount's name).
    pub entity: String,
    /// The node number.
    pub node: i32,
    /// The direction code.
    pub direction: i32,
}

impl Dof {
    /// No degree of freedom (`NONE`, node 0, direction 0).
    pub fn none() -> Self {
        Dof {
            entity: "NONE".into(),
            node: 0,
            direction: 0,
        }
    }
}

/// The ordinates of a dataset.
#[derive(Debug, Clone, PartialEq)]
pub enum Ordinates {
    /// Real values.
    Real(Vec<f64>),
    /// Complex values.
    Complex(Vec<C64>),
}

impl Ordinates {
    fn len(&self) -> usize {
        match self {
            Ordinates::Real(v) => v.len(),
            Ordinates::Complex(v) => v.len(),
        }
    }
}

/// One dataset 58.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset58 {
    /// The five ID lines (at most 80 characters each are kept; missing ones are `NONE`).
    pub ids: Vec<String>,
    /// The function type.
    pub function: FunctionType,
    /// The response degree of freedom.
    pub response: Dof,
    /// The reference degree of freedom.
    pub reference: Dof,
    /// The abscissa's quantity.
    pub abscissa: AxisQuantity,
    /// The ordinate's (numerator's) quantity.
    pub ordinate: AxisQuantity,
    /// The ordinate denominator's quantity (for a ratio), or [`AxisQuantity::None`].
    pub denominator: AxisQuantity,
    /// The abscissa values, ascending.
    pub x: Vec<f64>,
    /// The ordinates, one per abscissa value.
    pub data: Ordinates,
}

/// Why a dataset cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("UFF dataset \"{dataset}\": {reason}")]
pub struct UffError {
    /// The dataset's first ID line.
    pub dataset: String,
    /// Why.
    pub reason: String,
}

/// `value` in a Fortran `Ew.d` field: `d` digits after the point of a mantissa in [1, 10),
/// a signed two- or three-digit exponent, right-aligned in `width` characters.
fn fortran_e(value: f64, width: usize, digits: usize) -> String {
    let text = format!("{value:.digits$E}");
    let (mantissa, exponent) = text.split_once('E').unwrap_or((&text, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    format!("{:>width$}", format!("{mantissa}E{exponent:+03}"))
}

/// Whether `value` is kept exactly (to 1e-12 relative) by an `E13.5` field.
fn survives_e13(value: f64) -> bool {
    let back: f64 = fortran_e(value, 13, 5).trim().parse().unwrap_or(f64::NAN);
    (back - value).abs() <= 1e-12 * value.abs().max(f64::MIN_POSITIVE)
}

/// A text field of at most `width` characters, `NONE` when empty.
fn field(text: &str, width: usize) -> String {
    let t: String = text
        .chars()
        .filter(|c| !c.is_control())
        .take(width)
        .collect();
    if t.trim().is_empty() {
        "NONE".into()
    } else {
        t
    }
}

/// Appends dataset `d` to `out`.
pub fn write_dataset58(out: &mut String, d: &Dataset58) -> Result<(), UffError> {
    let name = d.ids.first().cloned().unwrap_or_default();
    let fail = |reason: String| UffError {
        dataset: name.clone(),
        reason,
    };
    let n = d.x.len();
    if n < 2 || d.data.len() != n {
        return Err(fail(format!(
            "needs at least 2 points and one ordinate per abscissa value (got {n} abscissa values, {} ordinates)",
            d.data.len()
        )));
    }
    if let Some(i) = d.x.iter().position(|v| !v.is_finite()) {
        return Err(fail(format!("abscissa value {i} is not finite")));
    }
    let bad_ordinate = match &d.data {
        Ordinates::Real(v) => v.iter().position(|v| !v.is_finite()),
        Ordinates::Complex(v) => v
            .iter()
            .position(|v| !(v.re.is_finite() && v.im.is_finite())),
    };
    if let Some(i) = bad_ordinate {
        return Err(fail(format!(
            "ordinate {i} is not finite (at abscissa {})",
            d.x[i]
        )));
    }
    let step = (d.x[n - 1] - d.x[0]) / (n - 1) as f64;
    let uniform =
        d.x.iter()
            .enumerate()
            .all(|(i, &v)| (v - (d.x[0] + step * i as f64)).abs() <= 1e-9 * step.abs());
    let even = uniform && step > 0.0 && survives_e13(d.x[0]) && survives_e13(step);
    let ord_type = match d.data {
        Ordinates::Real(_) => 4,
        Ordinates::Complex(_) => 6,
    };
    // Writing to a String cannot fail.
    let _ = writeln!(out, "{:>6}\n{:>6}", -1, 58);
    for i in 0..5 {
        let id = d.ids.get(i).map(String::as_str).unwrap_or("");
        let _ = writeln!(out, "{:<80}", field(id, 80));
    }
    let _ = writeln!(
        out,
        "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}",
        d.function.code(),
        1,
        0,
        0,
        field(&d.response.entity, 10),
        d.response.node,
        d.response.direction,
        field(&d.reference.entity, 10),
        d.reference.node,
        d.reference.direction
    );
    let (min, inc) = if even { (d.x[0], step) } else { (0.0, 0.0) };
    let _ = writeln!(
        out,
        "{:>10}{:>10}{:>10}{}{}{}",
        ord_type,
        n,
        i32::from(even),
        fortran_e(min, 13, 5),
        fortran_e(inc, 13, 5),
        fortran_e(0.0, 13, 5)
    );
    for axis in [d.abscissa, d.ordinate, d.denominator, AxisQuantity::None] {
        let (code, length, force, label, units) = axis.record();
        let _ = writeln!(
            out,
            "{code:>10}{length:>5}{force:>5}{:>5} {label:<20} {units:<20}",
            0
        );
    }
    let mut values: Vec<String> = Vec::new();
    match (&d.data, even) {
        (Ordinates::Real(v), true) => values.extend(v.iter().map(|y| fortran_e(*y, 20, 12))),
        (Ordinates::Complex(v), true) => values.extend(
            v.iter()
                .flat_map(|z| [fortran_e(z.re, 20, 12), fortran_e(z.im, 20, 12)]),
        ),
        (Ordinates::Real(v), false) => {
            for (pair, (x, y)) in d.x.iter().zip(v).enumerate() {
                out.push_str(&fortran_e(*x, 13, 5));
                out.push_str(&fortran_e(*y, 20, 12));
                if pair % 2 == 1 {
                    out.push('\n');
                }
            }
            if n % 2 == 1 {
                out.push('\n');
            }
        }
        (Ordinates::Complex(v), false) => {
            for (x, z) in d.x.iter().zip(v) {
                let _ = writeln!(
                    out,
                    "{}{}{}",
                    fortran_e(*x, 13, 5),
                    fortran_e(z.re, 20, 12),
                    fortran_e(z.im, 20, 12)
                );
            }
        }
    }
    for line in values.chunks(4) {
        out.push_str(&line.concat());
        out.push('\n');
    }
    let _ = writeln!(out, "{:>6}", -1);
    Ok(())
}

/// A whole file of datasets.
pub fn uff58_text(datasets: &[Dataset58]) -> Result<String, UffError> {
    let mut out = String::new();
    for d in datasets {
        write_dataset58(&mut out, d)?;
    }
    Ok(out)
}

/// The UFF direction code of a unit vector: `+-1`, `+-2`, `+-3` when it lies along a
/// coordinate axis (to 1e-9), else 0 (a scalar along the mount's own axis).
pub fn direction_code(unit: [f64; 3]) -> i32 {
    for (i, c) in unit.iter().enumerate() {
        if (c.abs() - 1.0).abs() < 1e-9 {
            let code = i as i32 + 1;
            return if *c > 0.0 { code } else { -code };
        }
    }
    0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_fields() {
        assert_eq!(fortran_e(1.0, 13, 5), "  1.00000E+00");
        assert_eq!(fortran_e(-2.5e-7, 20, 12), " -2.500000000000E-07");
        assert_eq!(fortran_e(1e120, 13, 5), " 1.00000E+120");
        assert!(survives_e13(1e-4) && survives_e13(10.0) && !survives_e13(20.01001001));
    }
}
