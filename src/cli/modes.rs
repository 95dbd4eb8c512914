//! `mountsim modes`: the scene's natural modes, their energy distributions and the torque
//! roll axis ([`crate::study::ModesReport`]), as a table or JSON.

use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;
use nalgebra::{Unit, Vector3};

use super::output::{outln, print_json};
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
    let v3 = |v: &[f64; 3]| format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2]);
    let tra = &report.tra;
    outln!(
        "torque axis {} ({}); torque roll axis {} through the engine's centre of mass, {:.2} deg from it",
        v3(&tra.torque_axis),
        tra.torque_axis_source,
        v3(&tra.direction),
        tra.angle_from_torque_axis_deg
    );
    if let (Some(i), Some(s), Some(a)) =
        (tra.roll_mode, tra.roll_tra_share, tra.roll_axis_angle_deg)
    {
        outln!(
            "roll mode: #{} at {:.4} Hz, {:.1} % of its kinetic energy is pure TRA roll; its rotation is {:.2} deg from the TRA",
            i + 1,
            report.modes[i].frequency_hz,
            100.0 * s,
            a
        );
    }
    outln!("kinetic energy, % of each mode's:");
    outln!(
        "{:>4} {:>12} {:>9} | {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>5} {:>6} | {:>5}  dominant",
        "#",
        "f Hz",
        "zeta",
        "x",
        "y",
        "z",
        "roll",
        "pitch",
        "yaw",
        "recv",
        "mounts",
        "TRA"
    );
    for (i, m) in report.modes.iter().enumerate() {
        let e = &m.energy;
        let pc = |x: f64| format!("{:>5.1}", 100.0 * x);
        let receiver: f64 = e.receiver.map_or(0.0, |r| r.iter().sum());
        outln!(
            "{:>4} {:>12.4} {:>9.5} | {} {} {} {} {} {} | {} {:>6.1} | {}  {}",
            i + 1,
            m.frequency_hz,
            m.damping_ratio,
            pc(e.engine[0]),
            pc(e.engine[1]),
            pc(e.engine[2]),
            pc(e.engine[3]),
            pc(e.engine[4]),
            pc(e.engine[5]),
            pc(receiver),
            100.0 * e.mounts.iter().sum::<f64>(),
            pc(m.tra_roll_share),
            if m.group.is_some() {
                m.dominant.clone()
            } else {
                format!("{} {:.0} %", m.dominant, 100.0 * m.share)
            }
        );
    }
    for (g, group) in report.groups.iter().enumerate() {
        let members: Vec<String> = group.modes.iter().map(|i| format!("#{}", i + 1)).collect();
        outln!(
            "group {}: modes {} within {:.3} to {:.3} Hz; averaged over the group, {}; per mount: {}",
            g + 1,
            members.join(" "),
            group.from_hz,
            group.to_hz,
            group.dominant,
            report
                .mount_names
                .iter()
                .zip(&group.energy.mounts)
                .map(|(n, s)| format!("{n} {:.1} %", 100.0 * s))
                .collect::<Vec<_>>()
                .join(", ")
        );
        for (i, pattern) in group.modes.iter().zip(&group.patterns) {
            outln!(
                "  #{} {:.4} Hz, mean chain displacement (largest +1): {}",
                i + 1,
                report.modes[*i].frequency_hz,
                report
                    .mount_names
                    .iter()
                    .zip(pattern)
                    .map(|(n, p)| format!("{n} {p:+.2}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if viscoelastic {
        outln!(
            "viscoelastic springs at each mode's own frequency (fixed point f = f_i(K(f)), |df/f| < {:e}): at most {} iterations",
            crate::linear::MODE_TOLERANCE,
            report.modes.iter().map(|m| m.iterations).max().unwrap_or(0)
        );
    }
    Ok(())
}
