//! One recorded tick and the CSV columns it becomes.

use railcosim_msgs::{DamperCommand, DamperForce, PlantState, TrackIrregularity, CORNERS};

/// Input present bits of a [`Row`].
pub const HAS_TRACK: u8 = 1;
/// Plant state present.
pub const HAS_STATE: u8 = 2;
/// Controller command present.
pub const HAS_COMMAND: u8 = 4;
/// Damper force present.
pub const HAS_FORCE: u8 = 8;
/// At least one input was a held (stale) value.
pub const ANY_STALE: u8 = 16;

/// The `present` bit of input `kind`.
pub fn present_bit(kind: railcosim_msgs::MsgKind) -> u8 {
    match kind {
        railcosim_msgs::MsgKind::Track => HAS_TRACK,
        railcosim_msgs::MsgKind::State => HAS_STATE,
        railcosim_msgs::MsgKind::Command => HAS_COMMAND,
        railcosim_msgs::MsgKind::Force => HAS_FORCE,
    }
}

/// Everything recorded for one tick (all `Copy`, stored in preallocated buffers).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Row {
    /// Tick of the recorded inputs.
    pub tick: u64,
    /// Time of that tick [s].
    pub t: f64,
    /// Presence and staleness bits.
    pub present: u8,
    /// Plant state at t.
    pub state: PlantState,
    /// Damper output stamped t.
    pub force: DamperForce,
    /// Controller command stamped t.
    pub command: DamperCommand,
    /// Mean rail height under the leading wheelset at t [m].
    pub rail_z: f64,
}

impl Row {
    /// Builds a row from the inputs of one tick.
    pub fn new(
        tick: u64,
        dt: f64,
        track: Option<&TrackIrregularity>,
        state: Option<&PlantState>,
        command: Option<&DamperCommand>,
        force: Option<&DamperForce>,
    ) -> Self {
        let mut present = 0;
        let mut row = Row {
            tick,
            t: tick as f64 * dt,
            ..Default::default()
        };
        if let Some(tr) = track {
            present |= HAS_TRACK;
            let r = &tr.wheelset[0][0];
            row.rail_z = 0.5 * (r.z_left + r.z_right);
        }
        if let Some(s) = state {
            present |= HAS_STATE;
            row.state = *s;
        }
        if let Some(c) = command {
            present |= HAS_COMMAND;
            row.command = *c;
        }
        if let Some(f) = force {
            present |= HAS_FORCE;
            row.force = *f;
        }
        row.present = present;
        row
    }
}

/// CSV header, units in brackets. Points: cg, front (floor above bogie 1), rear.
pub fn header() -> String {
    let mut h: Vec<String> = vec!["tick".into(), "t[s]".into(), "present".into()];
    for (q, unit) in [("az", "m/s^2"), ("ay", "m/s^2"), ("z", "m"), ("y", "m")] {
        for p in ["cg", "front", "rear"] {
            h.push(format!("{q}_{p}[{unit}]"));
        }
    }
    for (q, unit) in [
        ("stroke", "m"),
        ("stroke_rate", "m/s"),
        ("body_v", "m/s"),
        ("force", "N"),
        ("applied", "-"),
        ("command", "-"),
    ] {
        for c in 0..CORNERS {
            h.push(format!("{q}_{c}[{unit}]"));
        }
    }
    h.push("damper_status".into());
    h.push("active_controller".into());
    h.push("rail_z[m]".into());
    h.join(",")
}
