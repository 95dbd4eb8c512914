//! Argument types shared by the subcommands, parsed from free text with clear errors.

use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;

use crate::error::{Error, Result};
use crate::tmm::{omega_rad_s, Damping, EndCondition};

/// `--damping none | hysteretic | viscous:REF_HZ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampingArg(pub Damping);

impl FromStr for DampingArg {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "none" => Ok(DampingArg(Damping::None)),
            "hysteretic" => Ok(DampingArg(Damping::Hysteretic)),
            _ => {
                let hz = s.strip_prefix("viscous:").ok_or_else(|| {
                    format!("expected none, hysteretic or viscous:REF_HZ (got \"{s}\")")
                })?;
                let f = parse_positive(hz)?;
                Ok(DampingArg(Damping::Viscous {
                    reference_omega_rad_s: omega_rad_s(f),
                }))
            }
        }
    }
}

impl DampingArg {
    /// A short description for reports ([`Damping::describe`]).
    pub fn describe(&self) -> String {
        self.0.describe()
    }

    /// [`DampingArg::describe`] for a mount ([`crate::study::damping_description`]).
    pub fn describe_for(&self, mount: &crate::mount::Mount) -> String {
        crate::study::damping_description(mount, self.0)
    }
}

/// `--end free | mass:KG`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndArg(pub EndCondition);

impl FromStr for EndArg {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s == "free" {
            return Ok(EndArg(EndCondition::Free));
        }
        let kg = s
            .strip_prefix("mass:")
            .ok_or_else(|| format!("expected free or mass:KG (got \"{s}\")"))?;
        Ok(EndArg(EndCondition::Mass {
            mass_kg: parse_positive(kg)?,
        }))
    }
}

fn parse_positive(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("\"{s}\" is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be positive and finite (got {s})"))
    }
}

/// A linear frequency grid: `--f-min`, `--f-max`, `--points`.
#[derive(Debug, Clone, Args)]
pub struct FrequencyArgs {
    /// Lowest frequency, Hz.
    #[arg(long = "f-min", value_name = "HZ", default_value_t = 10.0)]
    pub f_min_hz: f64,
    /// Highest frequency, Hz.
    #[arg(long = "f-max", value_name = "HZ", default_value_t = 20_000.0)]
    pub f_max_hz: f64,
    /// Number of frequency points (linear spacing, both ends included).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub points: usize,
}

impl FrequencyArgs {
    /// The grid, checked: `0 <= f_min < f_max`, finite, `points >= 2`.
    pub fn grid(&self) -> Result<Vec<f64>> {
        if !(self.f_min_hz.is_finite() && self.f_min_hz >= 0.0) {
            return Err(Error::argument(
                "--f-min",
                format!("must be finite and not negative (got {})", self.f_min_hz),
            ));
        }
        if !(self.f_max_hz.is_finite() && self.f_max_hz > self.f_min_hz) {
            return Err(Error::argument(
                "--f-max",
                format!(
                    "must be finite and above --f-min (got {} Hz, --f-min {} Hz)",
                    self.f_max_hz, self.f_min_hz
                ),
            ));
        }
        if self.points < 2 {
            return Err(Error::argument(
                "--points",
                format!("needs at least 2 points (got {})", self.points),
            ));
        }
        let n = self.points - 1;
        Ok((0..=n)
            .map(|i| self.f_min_hz + (self.f_max_hz - self.f_min_hz) * i as f64 / n as f64)
            .collect())
    }
}

/// How results are written: a table on stdout (default), JSON or CSV, and an optional plot.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Print one JSON object instead of a table.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV instead of a table.
    #[arg(long)]
    pub csv: bool,
    /// Draw a plot into this file (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that already exist.
    #[arg(long)]
    pub force: bool,
}

/// Checks a `--lumped F_MAX_HZ` value.
pub fn check_lumped(f_max_hz: Option<f64>) -> Result<Option<f64>> {
    match f_max_hz {
        Some(f) if !(f.is_finite() && f > 0.0) => Err(Error::argument(
            "--lumped",
            format!("the lumping frequency must be positive and finite (got {f})"),
        )),
        other => Ok(other),
    }
}

/// Where `--rerun` sends the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunTarget {
    /// Spawn a viewer.
    Spawn,
    /// Connect to a running viewer (default address if None).
    Connect(Option<String>),
    /// Save to an .rrd file.
    Save(PathBuf),
}

impl RerunTarget {
    /// Parses `spawn`, `connect`, `connect=ADDR` or `save=FILE`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "spawn" => Ok(RerunTarget::Spawn),
            "connect" => Ok(RerunTarget::Connect(None)),
            _ => {
                if let Some(addr) = s.strip_prefix("connect=") {
                    if addr.is_empty() {
                        return Err(Error::argument("--rerun", "connect= needs an address"));
                    }
                    Ok(RerunTarget::Connect(Some(addr.to_string())))
                } else if let Some(file) = s.strip_prefix("save=") {
                    if file.is_empty() {
                        return Err(Error::argument("--rerun", "save= needs a file name"));
                    }
                    Ok(RerunTarget::Save(PathBuf::from(file)))
                } else {
                    Err(Error::argument(
                        "--rerun",
                        format!("expected spawn, connect[=ADDR] or save=FILE.rrd (got \"{s}\")"),
                    ))
                }
            }
        }
    }
}
