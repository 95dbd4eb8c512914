//! A run's summary as the text tables `mountsim run` prints: the metric window, each
//! mount's transmitted RMS and peak and bottom-force RMS, the snubbers' contacts, the energy
//! balance, and a transient's metrics over its event window (docs/physics.md, sections 5, 13
//! and 14).

use std::fmt;

use super::{RunSummary, TransientSummary};
use crate::record::EnergyBalance;

impl RunSummary {
    /// The summary as text, under a first line naming `scene` (each line ends in a newline).
    pub fn table<'a>(&'a self, scene: &'a str) -> impl fmt::Display + 'a {
        fmt::from_fn(move |f| write_summary(f, scene, self))
    }
}

impl TransientSummary {
    /// The transient metrics as text (each line ends in a newline).
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| write_transient(f, self))
    }
}

fn write_summary(f: &mut fmt::Formatter<'_>, scene: &str, s: &RunSummary) -> fmt::Result {
    writeln!(
        f,
        "{scene}: window {:.3} s to {:.3} s ({} samples)",
        s.window_s[0], s.window_s[1], s.samples
    )?;
    writeln!(
        f,
        "{:<16} {:>16} {:>16} {:>16}",
        "mount", "RMS m/s^2", "peak m/s^2", "force RMS N"
    )?;
    for m in &s.mounts {
        writeln!(
            f,
            "{:<16} {:>16.6e} {:>16.6e} {:>16.6e}",
            m.name, m.transmitted_rms_m_s2, m.transmitted_peak_m_s2, m.bottom_force_rms_n
        )?;
    }
    writeln!(f, "{:<16} {:>16.6e}", "all mounts", s.transmitted_rms_m_s2)?;
    writeln!(f, "{:<16} {:>16.6e}", "engine", s.engine_rms_m_s2)?;
    for n in &s.snubbers {
        for (side, c) in [("compression", &n.compression), ("rebound", &n.rebound)] {
            writeln!(
                f,
                "snubber {:<16} {side:<11} {} contacts, peak force {:.4e} N, closed {:.4e} s",
                n.mount, c.contacts, c.peak_force_n, c.closed_s
            )?;
        }
    }
    if let Some(e) = &s.energy {
        write_energy(f, e)?;
    }
    match &s.transient {
        Some(t) => write_transient(f, t),
        None => Ok(()),
    }
}

/// The energy balance (docs/physics.md, section 14) on two lines: what came in and where it
/// went, then what is left unexplained.
fn write_energy(f: &mut fmt::Formatter<'_>, e: &EnergyBalance) -> fmt::Result {
    let d = &e.dissipated_j;
    writeln!(
        f,
        "energy {:.3} s to {:.3} s: input {:.4e} J, dissipated {:.4e} J (mounts {:.4e}, snubbers {:.4e}, ground {:.4e}), stored change {:.4e} J",
        e.window_s[0], e.window_s[1], e.input_work_j, d.total, d.mounts, d.snubbers, d.ground, e.stored_change_j
    )?;
    writeln!(
        f,
        "energy residual {:.3e} J ({:.2e} of the energy the run moved)",
        e.residual_j, e.relative_residual
    )
}

fn write_transient(f: &mut fmt::Formatter<'_>, t: &TransientSummary) -> fmt::Result {
    writeln!(
        f,
        "transient: event window {:.3} s to {:.3} s ({} samples); running RMS fast {} s (exponential), MTVV {} s (linear)",
        t.window_s[0], t.window_s[1], t.samples, t.fast_time_constant_s, t.mtvv_integration_s
    )?;
    writeln!(
        f,
        "{:<16} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "mount",
        "peak m/s^2",
        "RMS m/s^2",
        "fast max",
        "MTVV m/s^2",
        "defl. start m",
        "defl. change m"
    )?;
    for m in &t.mounts {
        writeln!(
            f,
            "{:<16} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
            m.name,
            m.transmitted_peak_m_s2,
            m.transmitted_rms_m_s2,
            m.max_fast_rms_m_s2,
            m.mtvv_m_s2,
            m.deflection_start_m,
            m.deflection_peak_change_m
        )?;
    }
    let a = &t.all_mounts;
    writeln!(
        f,
        "{:<16} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
        "all mounts",
        a.transmitted_peak_m_s2,
        a.transmitted_rms_m_s2,
        a.max_fast_rms_m_s2,
        a.mtvv_m_s2
    )?;
    let r = &t.engine_roll;
    writeln!(
        f,
        "engine roll: start {:.4e} rad, range {:.4e} to {:.4e} rad, peak change {:.4e} rad ({:.3} deg)",
        r.start_rad,
        r.min_rad,
        r.max_rad,
        r.peak_change_rad,
        r.peak_change_rad.to_degrees()
    )
}

#[cfg(test)]
mod tests {
    use super::super::{MetricsRecorder, MountMetrics, RunSummary};
    use super::EnergyBalance;
    use crate::record::Dissipation;

    fn summary() -> RunSummary {
        let mount = |name: &str, k: f64| MountMetrics {
            name: name.into(),
            transmitted_rms_m_s2: 1.234_567_89e-3 * k,
            transmitted_peak_m_s2: 2.5e-3 * k,
            bottom_force_rms_n: 0.75 * k,
        };
        // Built from an empty recorder, so that the fields this test does not set keep
        // their own values.
        let mut s = MetricsRecorder::summary_only(0.0, Vec::new()).summary();
        s.transmitted_rms_m_s2 = 1.5e-3;
        s.mounts = vec![mount("front_left", 1.0), mount("rear", 3.0)];
        s.engine_rms_m_s2 = 4.0e-2;
        s.window_s = [0.5, 1.0];
        s.samples = 5001;
        s
    }

    /// The table reads back: one row per mount, in order, whose numbers are the summary's
    /// to the 7 significant digits printed, under the window line.
    #[test]
    fn the_table_reads_back_as_the_summary() {
        let s = summary();
        let text = s.table("scenes/x.json").to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "scenes/x.json: window 0.500 s to 1.000 s (5001 samples)"
        );
        assert_eq!(lines.len(), 2 + s.mounts.len() + 2, "{text}");
        for (line, m) in lines[2..].iter().zip(&s.mounts) {
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words[0], m.name);
            let values: Vec<f64> = words[1..]
                .iter()
                .map(|w| w.parse().expect("a number"))
                .collect();
            let expected = [
                m.transmitted_rms_m_s2,
                m.transmitted_peak_m_s2,
                m.bottom_force_rms_n,
            ];
            for (v, e) in values.iter().zip(expected) {
                assert!((v - e).abs() <= 5e-7 * e.abs(), "{v} against {e}");
            }
        }
        assert!(text.ends_with('\n'));
        assert!(lines[lines.len() - 1].starts_with("engine"));
    }

    /// The energy lines carry the balance's own numbers, to the digits printed, after the
    /// engine line.
    #[test]
    fn the_energy_lines_read_back_as_the_balance() {
        let mut s = summary();
        s.energy = Some(EnergyBalance {
            window_s: [0.0, 2.0],
            input_work_j: 0.805,
            dissipated_j: Dissipation {
                mounts: 8.3e-3,
                snubbers: 7.2e-2,
                ground: 0.805,
                total: 8.853e-1,
            },
            stored_change_j: -8.03e-2,
            residual_j: -4.3e-10,
            relative_residual: -4.9e-10,
        });
        let text = s.table("scenes/x.json").to_string();
        let lines: Vec<&str> = text.lines().collect();
        let numbers = |line: &str| -> Vec<f64> {
            line.split([' ', ',', '(', ')'])
                .filter_map(|w| w.parse().ok())
                .collect()
        };
        let n = lines.len();
        assert!(lines[n - 3].starts_with("engine"), "{text}");
        assert_eq!(
            numbers(lines[n - 2]),
            [0.0, 2.0, 0.805, 8.853e-1, 8.3e-3, 7.2e-2, 0.805, -8.03e-2],
            "{text}"
        );
        assert_eq!(numbers(lines[n - 1]), [-4.3e-10, -4.9e-10], "{text}");
    }
}
