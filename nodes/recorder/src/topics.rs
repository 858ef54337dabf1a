//! The MCAP channels of `run.mcap`: topics, JSON schemas and the message text of each tick.
//!
//! | topic | one message per | content |
//! |---|---|---|
//! | `/carbody` | tick | acceleration and displacement at `cg`, `front`, `rear` |
//! | `/suspension` | tick | corner strokes, rates, body velocities, damper forces and commands |
//! | `/track` | tick | rail height under the leading wheelset, input presence bits |
//! | `/events` | event | every run event (rejections, stale inputs, fail-safe, swaps, gaps) |
//! | `/ride/indices` | flush (1000 ticks) | live ride indices over the last window |
//!
//! Log times are simulation time, tick x dt, in nanoseconds.

use crate::channels::Row;
use crate::csv::push_id;
use crate::format::{array, number};
use crate::mcap::ChannelSpec;
use railcosim_msgs::force::STATUS_FAILSAFE;
use std::fmt::Write;

/// Channel id of `/carbody`.
pub const CARBODY: u16 = 1;
/// Channel id of `/suspension`.
pub const SUSPENSION: u16 = 2;
/// Channel id of `/track`.
pub const TRACK: u16 = 3;
/// Channel id of `/events`.
pub const EVENTS: u16 = 4;
/// Channel id of `/ride/indices`.
pub const INDICES: u16 = 5;

const CARBODY_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim carbody motion","type":"object","properties":{"t":{"type":"number","description":"simulation time [s]"},"cg":{"$ref":"#/definitions/point"},"front":{"$ref":"#/definitions/point"},"rear":{"$ref":"#/definitions/point"}},"required":["t","cg","front","rear"],"definitions":{"point":{"type":"object","properties":{"az":{"type":"number","description":"vertical acceleration, up positive [m/s^2]"},"ay":{"type":"number","description":"lateral acceleration, left positive [m/s^2]"},"z":{"type":"number","description":"vertical displacement from equilibrium [m]"},"y":{"type":"number","description":"lateral displacement [m]"}},"required":["az","ay","z","y"]}}}"##;

const SUSPENSION_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim secondary vertical suspension, corners 0 front-left, 1 front-right, 2 rear-left, 3 rear-right","type":"object","properties":{"t":{"type":"number","description":"simulation time [s]"},"stroke":{"type":"array","items":{"type":"number"},"description":"relative displacement, extension positive [m]"},"stroke_rate":{"type":"array","items":{"type":"number"},"description":"relative velocity [m/s]"},"body_velocity":{"type":"array","items":{"type":"number"},"description":"absolute carbody velocity above the corner [m/s]"},"force":{"type":"array","items":{"type":"number"},"description":"damper force, tension positive [N]"},"applied":{"type":"array","items":{"type":"number"},"description":"command the damper applied [-]"},"command":{"type":"array","items":{"type":"number"},"description":"controller command [-]"},"status":{"type":"integer","description":"damper status bits: 1 fail-safe, 2 clamped"},"failsafe":{"type":"boolean"},"active":{"type":"string","description":"active controller"}},"required":["t","stroke","force","command","status","active"]}"##;

const TRACK_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim track input","type":"object","properties":{"t":{"type":"number","description":"simulation time [s]"},"rail_z":{"type":"number","description":"mean rail height under the leading wheelset [m]"},"present":{"type":"integer","description":"inputs present: 1 track, 2 state, 4 command, 8 force, 16 any stale"}},"required":["t","rail_z","present"]}"##;

const EVENTS_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim run event","type":"object","properties":{"tick":{"type":"integer"},"t":{"type":"number","description":"simulation time [s]"},"node":{"type":"string","description":"node that reports it"},"kind":{"type":"string","description":"rejected, deadline-miss, stale-input, fail-safe-enter, fail-safe-exit, command-clamped, controller-swap, strategy-swap, gap, node-lost, note"}},"required":["tick","t","node","kind"]}"##;

const INDICES_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim live ride indices over the last window","type":"object","properties":{"tick":{"type":"integer"},"t":{"type":"number","description":"end of the window [s]"},"window_s":{"type":"number","description":"window length [s]"},"settle_s":{"type":"number","description":"settling time before the first window [s]"},"points":{"type":"array","items":{"type":"object","properties":{"point":{"type":"string"},"rms_vertical":{"type":"number","description":"[m/s^2]"},"rms_lateral":{"type":"number","description":"[m/s^2]"},"sperling_vertical":{"type":"object"},"sperling_lateral":{"type":"object"},"a_w_vertical_wk":{"type":"number","description":"ISO 2631-1 [m/s^2]"},"a_w_vertical_wb":{"type":"number","description":"ISO 2631-4 [m/s^2]"},"a_w_lateral_wd":{"type":"number","description":"[m/s^2]"},"n_mv":{"type":["number","null"],"description":"EN 12299 mean comfort so far"}},"required":["point"]}}},"required":["tick","t","points"]}"##;

/// Every channel, in id order (ids 1..).
pub const CHANNELS: [ChannelSpec; 5] = [
    ChannelSpec {
        topic: "/carbody",
        schema_name: "railcosim.Carbody",
        schema: CARBODY_SCHEMA,
    },
    ChannelSpec {
        topic: "/suspension",
        schema_name: "railcosim.Suspension",
        schema: SUSPENSION_SCHEMA,
    },
    ChannelSpec {
        topic: "/track",
        schema_name: "railcosim.Track",
        schema: TRACK_SCHEMA,
    },
    ChannelSpec {
        topic: "/events",
        schema_name: "railcosim.Event",
        schema: EVENTS_SCHEMA,
    },
    ChannelSpec {
        topic: "/ride/indices",
        schema_name: "railcosim.LiveIndices",
        schema: INDICES_SCHEMA,
    },
];

/// `/carbody` message of `r`.
pub fn carbody(out: &mut String, r: &Row) {
    let s = &r.state;
    out.push_str("{\"t\":");
    number(out, r.t);
    for (p, name) in ["cg", "front", "rear"].iter().enumerate() {
        let _ = write!(out, ",\"{name}\":{{\"az\":");
        number(out, s.acc_vertical[p]);
        out.push_str(",\"ay\":");
        number(out, s.acc_lateral[p]);
        out.push_str(",\"z\":");
        number(out, s.disp_vertical[p]);
        out.push_str(",\"y\":");
        number(out, s.disp_lateral[p]);
        out.push('}');
    }
    out.push('}');
}

/// `/suspension` message of `r`.
pub fn suspension(out: &mut String, r: &Row) {
    let s = &r.state;
    out.push_str("{\"t\":");
    number(out, r.t);
    for (name, v) in [
        ("stroke", &s.stroke),
        ("stroke_rate", &s.stroke_rate),
        ("body_velocity", &s.body_velocity),
        ("force", &r.force.force),
        ("applied", &r.force.command),
        ("command", &r.command.command),
    ] {
        let _ = write!(out, ",\"{name}\":");
        array(out, v);
    }
    let fs = r.force.status & STATUS_FAILSAFE != 0;
    let _ = write!(
        out,
        ",\"status\":{},\"failsafe\":{fs},\"active\":\"",
        r.force.status
    );
    push_id(out, &r.force.active.0);
    out.push_str("\"}");
}

/// `/track` message of `r`.
pub fn track(out: &mut String, r: &Row) {
    out.push_str("{\"t\":");
    number(out, r.t);
    out.push_str(",\"rail_z\":");
    number(out, r.rail_z);
    let _ = write!(out, ",\"present\":{}}}", r.present);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_json_matching_their_schemas() {
        for c in CHANNELS {
            let v: serde_json::Value = serde_json::from_str(c.schema).expect(c.topic);
            assert_eq!(v["type"], "object");
        }
        let mut r = Row {
            t: 0.25,
            ..Default::default()
        };
        r.state.acc_vertical = [0.5, -1.5e-7, 2.0];
        r.force = railcosim_msgs::DamperForce {
            force: [100.0, -200.0, 0.0, 1.0],
            status: STATUS_FAILSAFE,
            active: railcosim_msgs::SenderId::new("ctl-b").unwrap(),
            ..Default::default()
        };
        let mut s = String::new();
        carbody(&mut s, &r);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["front"]["az"], -1.5e-7);
        assert_eq!(v["rear"]["az"], 2.0);
        s.clear();
        suspension(&mut s, &r);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["force"][1], -200.0);
        assert_eq!(v["failsafe"], true);
        assert_eq!(v["active"], "ctl-b");
        s.clear();
        track(&mut s, &r);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["t"], 0.25);
    }
}
