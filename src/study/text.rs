//! What the reports share when they are read as text: a one-line description of a mount for
//! their headers, and columns of numbers written as a table or as CSV.

use std::fmt;

use crate::mount::Mount;

/// A one-line description of a mount, for headers: its cell's segments, its end segments,
/// length, mass and static stiffness.
pub fn mount_description(mount: &Mount) -> String {
    let cell: Vec<String> = mount
        .cell()
        .iter()
        .map(|s| {
            format!(
                "{} D {:.1} mm L {:.1} mm",
                s.material.name,
                s.diameter_m * 1e3,
                s.length_m * 1e3
            )
        })
        .collect();
    format!(
        "{}: {} cell(s) of [{}]{}; length {:.1} mm, mass {:.4} kg, static stiffness {:.4e} N/m",
        mount.name(),
        mount.cells(),
        cell.join(" | "),
        if mount.engine_end().is_empty() && mount.receiver_end().is_empty() {
            String::new()
        } else {
            format!(
                " with {} + {} end segment(s)",
                mount.engine_end().len(),
                mount.receiver_end().len()
            )
        },
        mount.length_m() * 1e3,
        mount.mass_kg(),
        mount.static_stiffness_n_m()
    )
}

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

/// Columns of equal length as a table (headings right-aligned over their columns, one
/// space apart) or as CSV (names, then rows); each line ends in a newline.
pub fn columns(columns: &[Column], csv: bool) -> impl fmt::Display + '_ {
    fmt::from_fn(move |f| {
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
        writeln!(f, "{}", header.join(sep))?;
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
            writeln!(f, "{}", row.join(sep))?;
        }
        Ok(())
    })
}
