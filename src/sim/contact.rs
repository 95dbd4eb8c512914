//! A snubber in the time loop: its force on the bodies each step, its contact events, and the
//! work it absorbs (docs/physics.md, section 12).
//!
//! The force is evaluated once per body step from the attachment points' state at the start
//! of the step, like the lateral springs, and held over the step. Engagement and release are
//! found between two steps by linear interpolation of the compression to the gap, which
//! places them to second order in the step; the penetration rate at the event is interpolated
//! the same way. The work the stop absorbs is the trapezoidal sum
//! `sum (F_k + F_(k+1)) (c_(k+1) - c_k) / 2` along the discrete path, which for the elastic part
//! equals the stored energy `k delta^2 / 2` exactly (the force is linear in `delta`) except in
//! the steps that cross a gap; less the elastic energy still stored in the stop, it is the
//! energy the contact damping dissipated, to second order in the step.

use crate::mount::{ContactSide, Snubber};
use crate::record::{ContactEvent, ContactPhase};

/// An open contact.
#[derive(Debug, Clone, Copy)]
struct OpenContact {
    side: ContactSide,
    engaged_at_s: f64,
    peak_force_n: f64,
}

/// One mount's snubber during a run.
#[derive(Debug, Clone)]
pub struct SnubberState {
    /// The mount's index in the scene.
    mount: usize,
    snubber: Snubber,
    /// The mount's compression at the static balance the run started from, m: the gaps are
    /// measured from it.
    rest_compression_m: f64,
    /// The compression from the balance, its rate, the time and the force at the previous
    /// step.
    previous: Option<(f64, f64, f64, f64)>,
    open: Option<OpenContact>,
    /// Work absorbed by the stop so far, J.
    absorbed_j: f64,
    /// Contacts engaged so far, per side `[compression, rebound]`.
    engagements: [u64; 2],
    /// The largest contact force so far, per side, N.
    peak_force_n: [f64; 2],
}

fn index(side: ContactSide) -> usize {
    match side {
        ContactSide::Compression => 0,
        ContactSide::Rebound => 1,
    }
}

impl SnubberState {
    /// The snubber of mount `mount`, whose compression from its unloaded length is
    /// `rest_compression_m` at the static balance the run starts from. Its stops are open
    /// there: the gaps are not negative. Each stop closes `rounding_m` beyond its gap: the
    /// compression at rest is known to the rounding of the positions it is a difference of,
    /// and a stop with no gap would otherwise close and open on that rounding, step after
    /// step, with no force worth the name (41 contacts in 0.5 s on the standard scene at rest
    /// with zero gaps). The caller gives some thousands of times the rounding of the positions,
    /// far below any gap a mount has.
    pub fn new(mount: usize, snubber: Snubber, rest_compression_m: f64, rounding_m: f64) -> Self {
        let snubber = Snubber {
            compression_gap_m: snubber.compression_gap_m.map(|g| g + rounding_m),
            rebound_gap_m: snubber.rebound_gap_m.map(|g| g + rounding_m),
            ..snubber
        };
        SnubberState {
            mount,
            snubber,
            rest_compression_m,
            previous: None,
            open: None,
            absorbed_j: 0.0,
            engagements: [0; 2],
            peak_force_n: [0.0; 2],
        }
    }

    /// The force along the compression for this step (positive resists compression), N,
    /// from the compression from the unloaded length `unloaded_compression_m` and its rate at
    /// time `time_s`; the contact events since the previous step are appended to `events`.
    pub fn step(
        &mut self,
        time_s: f64,
        unloaded_compression_m: f64,
        rate_m_s: f64,
        events: &mut Vec<ContactEvent>,
    ) -> f64 {
        let compression_m = unloaded_compression_m - self.rest_compression_m;
        let contact = self.snubber.contact(compression_m, rate_m_s);
        let force = match contact {
            Some(c) if c.side == ContactSide::Compression => c.force_n,
            Some(c) => -c.force_n,
            None => 0.0,
        };
        if let Some((c0, r0, t0, f0)) = self.previous {
            self.absorbed_j += 0.5 * (f0 + force) * (compression_m - c0);
            let now = contact.map(|c| c.side);
            let was = self.open.map(|o| o.side);
            if was != now {
                // A release of the open contact, then (also in the same step, for a jump
                // from one stop to the other) an engagement of the new one.
                if let Some(open) = self.open.take() {
                    let (t, rate) =
                        self.crossing(open.side, (c0, r0, t0), (compression_m, rate_m_s, time_s));
                    events.push(ContactEvent {
                        time_s: t,
                        mount: self.mount,
                        side: open.side,
                        phase: ContactPhase::Release,
                        penetration_rate_m_s: penetration_rate(open.side, rate),
                        peak_force_n: Some(open.peak_force_n),
                        duration_s: Some(t - open.engaged_at_s),
                    });
                }
                if let Some(side) = now {
                    let (t, rate) =
                        self.crossing(side, (c0, r0, t0), (compression_m, rate_m_s, time_s));
                    self.engagements[index(side)] += 1;
                    self.open = Some(OpenContact {
                        side,
                        engaged_at_s: t,
                        peak_force_n: 0.0,
                    });
                    events.push(ContactEvent {
                        time_s: t,
                        mount: self.mount,
                        side,
                        phase: ContactPhase::Engage,
                        penetration_rate_m_s: penetration_rate(side, rate),
                        peak_force_n: None,
                        duration_s: None,
                    });
                }
            }
        }
        if let Some(c) = contact {
            if let Some(open) = self.open.as_mut() {
                open.peak_force_n = open.peak_force_n.max(c.force_n);
            }
            let i = index(c.side);
            self.peak_force_n[i] = self.peak_force_n[i].max(c.force_n);
        }
        self.previous = Some((compression_m, rate_m_s, time_s, force));
        force
    }

    /// The time and compression rate at which the compression crossed `side`'s gap between
    /// two steps, by linear interpolation.
    fn crossing(
        &self,
        side: ContactSide,
        (c0, r0, t0): (f64, f64, f64),
        (c1, r1, t1): (f64, f64, f64),
    ) -> (f64, f64) {
        let gap = self.snubber.gap_m(side).unwrap_or(0.0);
        let boundary = match side {
            ContactSide::Compression => gap,
            ContactSide::Rebound => -gap,
        };
        let s = if c1 != c0 {
            ((boundary - c0) / (c1 - c0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (t0 + s * (t1 - t0), r0 + s * (r1 - r0))
    }

    /// The snubber.
    pub fn snubber(&self) -> &Snubber {
        &self.snubber
    }

    /// The work the stop has absorbed from the bodies so far, J.
    pub fn absorbed_work_j(&self) -> f64 {
        self.absorbed_j
    }

    /// The elastic energy stored in the stop at a compression from the unloaded length, J.
    pub fn elastic_energy_at_j(&self, unloaded_compression_m: f64) -> f64 {
        self.snubber
            .elastic_energy_j(unloaded_compression_m - self.rest_compression_m)
    }

    /// The elastic energy stored in the stop at the last step's compression, J.
    pub fn stored_energy_j(&self) -> f64 {
        self.previous
            .map_or(0.0, |(c, ..)| self.snubber.elastic_energy_j(c))
    }

    /// The energy the contact damping has dissipated so far, J: absorbed work less the
    /// elastic energy still stored.
    pub fn dissipated_j(&self) -> f64 {
        self.absorbed_j - self.stored_energy_j()
    }

    /// Contacts engaged so far on `side`.
    pub fn engagements(&self, side: ContactSide) -> u64 {
        self.engagements[index(side)]
    }

    /// The largest contact force so far on `side`, N.
    pub fn peak_force_n(&self, side: ContactSide) -> f64 {
        self.peak_force_n[index(side)]
    }

    /// The mount's index.
    pub fn mount(&self) -> usize {
        self.mount
    }
}

/// The penetration rate on `side` for a compression rate, m/s (positive: closing).
fn penetration_rate(side: ContactSide, compression_rate_m_s: f64) -> f64 {
    match side {
        ContactSide::Compression => compression_rate_m_s,
        ContactSide::Rebound => -compression_rate_m_s,
    }
}
