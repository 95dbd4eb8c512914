//! Columns of numbers printed as a table or as CSV.

use super::outln;
use crate::error::Result;

/// How a table column writes its numbers: fixed decimals or an exponent, right-aligned to
/// a width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NumberFormat {
    /// `{:>width.decimals}`.
    Fixed {
        /// Column width, characters.
        width: usize,
        /// Decimals.
        decimals: usize,
    },
    /// `{:>width.decimals e}`.
    Exp {
        /// Column width, characters.
        width: usize,
        /// Decimals of the mantissa.
        decimals: usize,
    },
}

/// One column of numbers, as a table column (heading, format) and as a CSV column (name,
/// shortest round-trip text).
#[derive(Debug, Clone)]
pub struct Column {
    /// The CSV header.
    pub csv_name: String,
    /// The table heading.
    pub heading: String,
    /// The table format.
    pub format: NumberFormat,
    /// One value per row.
    pub values: Vec<f64>,
}

/// Prints columns of equal length as a table (headings right-aligned over their columns,
/// one space apart) or as CSV (names, then rows).
pub fn print_columns(columns: &[Column], csv: bool) -> Result<()> {
    let rows = columns.first().map_or(0, |c| c.values.len());
    let sep = if csv { "," } else { " " };
    let header: Vec<String> = columns
        .iter()
        .map(|c| match (csv, c.format) {
            (true, _) => c.csv_name.clone(),
            (false, NumberFormat::Fixed { width, .. } | NumberFormat::Exp { width, .. }) => {
                format!("{:>width$}", c.heading)
            }
        })
        .collect();
    outln!("{}", header.join(sep));
    for i in 0..rows {
        let row: Vec<String> = columns
            .iter()
            .map(|c| {
                let v = c.values[i];
                match (csv, c.format) {
                    (true, _) => v.to_string(),
                    (false, NumberFormat::Fixed { width, decimals }) => {
                        format!("{v:>width$.decimals$}")
                    }
                    (false, NumberFormat::Exp { width, decimals }) => {
                        format!("{v:>width$.decimals$e}")
                    }
                }
            })
            .collect();
        outln!("{}", row.join(sep));
    }
    Ok(())
}
