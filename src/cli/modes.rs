//! `mountsim modes`: the scene's natural modes, their energy distributions and the torque
//! roll axis ([`crate::study::ModesReport`]), as a table or JSON.

use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;
use nalgebra::{Unit, Vector3};

use super::output::{print_json, print_text};
use crate::error::{Error, Result};
use crate::study::{closed_in_operating_range, scene_torque_axis, ModesReport};

/// Arguments of `mountsim modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Only modes below this frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 2000.0)]
    pub f_max: f64,
    /// The torque axis X,Y,Z (engine frame) whose torque roll axis is reported. Default: the
    /// axis of the scene's torques, else of its rotating rotors (the crank axis), else x.
    #[arg(long, value_name = "X,Y,Z")]
    pub torque_axis: Option<AxisArg>,
    /// Modes within this many percent of their neighbour's frequency are reported as a group.
    #[arg(long, value_name = "PERCENT", default_value_t = 1.0)]
    pub group_within_percent: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `--torque-axis X,Y,Z`: a non-zero direction, normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisArg(pub Unit<Vector3<f64>>);

impl FromStr for AxisArg {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let parts: Vec<&str> = s.split(',').collect();
        if parts.len() != 3 {
            return Err(format!("expected X,Y,Z (got \"{s}\")"));
        }
        let mut v = Vector3::zeros();
        for (i, p) in parts.iter().enumerate() {
            v[i] = p
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("\"{p}\" is not a finite number"))?;
        }
        Unit::try_new(v, 1e-12)
            .map(AxisArg)
            .ok_or_else(|| format!("the axis \"{s}\" has no direction"))
    }
}

/// Runs `mountsim modes`.
pub fn run(args: &ModesArgs) -> Result<()> {
    if !(args.group_within_percent.is_finite() && args.group_within_percent >= 0.0) {
        return Err(Error::argument(
            "--group-within-percent",
            format!(
                "must be finite and not negative (got {})",
                args.group_within_percent
            ),
        ));
    }
    let crate::CheckedScene { model, linear, .. } = crate::load(&args.scene)?;
    for c in closed_in_operating_range(&model, &linear) {
        eprintln!(
            "warning: {}: {} (the modes are those with every stop open)",
            args.scene.display(),
            c.describe()
        );
    }
    let axis = match args.torque_axis {
        Some(AxisArg(a)) => (a, "--torque-axis".to_string()),
        None => scene_torque_axis(&model),
    };
    let report = ModesReport::of(
        &model,
        &linear,
        args.f_max,
        axis,
        args.group_within_percent / 100.0,
    );
    let viscoelastic = !linear.viscoelastic.is_empty();
    if args.json {
        return print_json(&report);
    }
    print_text(report.table(viscoelastic))
}
