//! The MCAP channels of `run.mcap`: topics, schemas and the message bytes of each tick.
//!
//! | topic | one message per | encoding | content |
//! |---|---|---|---|
//! | `/carbody` | tick | CDR, `ros2msg` schema `railcosim/msg/Carbody` | acceleration and displacement at `cg`, `front`, `rear` |
//! | `/suspension` | tick | CDR, `railcosim/msg/Suspension` | corner strokes, rates, body velocities, damper forces and commands |
//! | `/track` | tick | CDR, `railcosim/msg/Track` | rail height under the leading wheelset, input presence bits |
//! | `/events` | event | JSON, JSON schema | every run event (rejections, stale inputs, fail-safe, swaps, gaps) |
//! | `/ride/indices` | flush (1000 ticks) | JSON, JSON schema | live ride indices over the last window |
//!
//! The tick channels are binary (ROS 2 CDR, [`crate::cdr`]) because they are written every
//! tick and formatting their 40 numbers as text would cost more than the rest of the recorder;
//! Foxglove decodes `ros2msg` + `cdr` natively and plots every field (`/carbody.cg.az`). The
//! two sparse channels stay JSON. Log times are simulation time, tick x dt, in nanoseconds.

use crate::cdr::Cdr;
use crate::channels::Row;
use crate::csv::id_bytes;
use crate::mcap::ChannelSpec;
use railcosim_msgs::force::STATUS_FAILSAFE;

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

const CARBODY_SCHEMA: &str = concat!(
    "# railcosim carbody motion at the centre of gravity and on the floor above each bogie\n",
    "float64 t # simulation time [s]\n",
    "railcosim/Point cg\n",
    "railcosim/Point front\n",
    "railcosim/Point rear\n",
    // The sub-message, in the concatenated-definition form rosbag2 writes.
    "================================================================================\n",
    "MSG: railcosim/Point\n",
    "float64 az # vertical acceleration, up positive [m/s^2]\n",
    "float64 ay # lateral acceleration, left positive [m/s^2]\n",
    "float64 z # vertical displacement from equilibrium [m]\n",
    "float64 y # lateral displacement [m]\n",
);

const SUSPENSION_SCHEMA: &str = concat!(
    "# railcosim secondary vertical suspension; corners 0 front-left, 1 front-right, 2 rear-left, 3 rear-right\n",
    "float64 t # simulation time [s]\n",
    "float64[4] stroke # relative displacement, extension positive [m]\n",
    "float64[4] stroke_rate # relative velocity [m/s]\n",
    "float64[4] body_velocity # absolute carbody velocity above the corner [m/s]\n",
    "float64[4] force # damper force, tension positive [N]\n",
    "float64[4] applied # command the damper applied [-]\n",
    "float64[4] command # controller command [-]\n",
    "uint32 status # damper status bits: 1 fail-safe, 2 clamped\n",
    "bool failsafe\n",
    "string active # active controller\n",
);

const TRACK_SCHEMA: &str = concat!(
    "# railcosim track input\n",
    "float64 t # simulation time [s]\n",
    "float64 rail_z # mean rail height under the leading wheelset [m]\n",
    "uint8 present # inputs present: 1 track, 2 state, 4 command, 8 force, 16 any stale\n",
);

const EVENTS_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim run event","type":"object","properties":{"tick":{"type":"integer"},"t":{"type":"number","description":"simulation time [s]"},"node":{"type":"string","description":"node that reports it"},"kind":{"type":"string","description":"rejected, deadline-miss, stale-input, fail-safe-enter, fail-safe-exit, command-clamped, controller-swap, strategy-swap, gap, node-lost, note"}},"required":["tick","t","node","kind"]}"##;

const INDICES_SCHEMA: &str = r##"{"$schema":"http://json-schema.org/draft-07/schema#","title":"railcosim live ride indices over the last window","type":"object","properties":{"tick":{"type":"integer"},"t":{"type":"number","description":"end of the window [s]"},"window_s":{"type":"number","description":"window length [s]"},"settle_s":{"type":"number","description":"settling time before the first window [s]"},"points":{"type":"array","items":{"type":"object","properties":{"point":{"type":"string"},"rms_vertical":{"type":"number","description":"[m/s^2]"},"rms_lateral":{"type":"number","description":"[m/s^2]"},"sperling_vertical":{"type":"object"},"sperling_lateral":{"type":"object"},"a_w_vertical_wk":{"type":"number","description":"ISO 2631-1 [m/s^2]"},"a_w_vertical_wb":{"type":"number","description":"ISO 2631-4 [m/s^2]"},"a_w_lateral_wd":{"type":"number","description":"[m/s^2]"},"n_mv":{"type":["number","null"],"description":"EN 12299 mean comfort so far"}},"required":["point"]}}},"required":["tick","t","points"]}"##;

const fn ros2(topic: &'static str, schema_name: &'static str, schema: &'static str) -> ChannelSpec {
    ChannelSpec {
        topic,
        schema_name,
        schema_encoding: "ros2msg",
        message_encoding: "cdr",
        schema,
    }
}

const fn json(topic: &'static str, schema_name: &'static str, schema: &'static str) -> ChannelSpec {
    ChannelSpec {
        topic,
        schema_name,
        schema_encoding: "jsonschema",
        message_encoding: "json",
        schema,
    }
}

/// Every channel, in id order (ids 1..).
pub const CHANNELS: [ChannelSpec; 5] = [
    ros2("/carbody", "railcosim/msg/Carbody", CARBODY_SCHEMA),
    ros2("/suspension", "railcosim/msg/Suspension", SUSPENSION_SCHEMA),
    ros2("/track", "railcosim/msg/Track", TRACK_SCHEMA),
    json("/events", "railcosim.Event", EVENTS_SCHEMA),
    json("/ride/indices", "railcosim.LiveIndices", INDICES_SCHEMA),
];

/// `/carbody` message of `r` (CDR of `railcosim/msg/Carbody`).
pub fn carbody(out: &mut Vec<u8>, r: &Row) {
    let s = &r.state;
    let mut c = Cdr::begin(out);
    c.f64(r.t);
    for p in 0..3 {
        c.f64s(&[
            s.acc_vertical[p],
            s.acc_lateral[p],
            s.disp_vertical[p],
            s.disp_lateral[p],
        ]);
    }
}

/// `/suspension` message of `r` (CDR of `railcosim/msg/Suspension`).
pub fn suspension(out: &mut Vec<u8>, r: &Row) {
    let s = &r.state;
    let mut c = Cdr::begin(out);
    c.f64(r.t);
    for v in [
        &s.stroke,
        &s.stroke_rate,
        &s.body_velocity,
        &r.force.force,
        &r.force.command,
        &r.command.command,
    ] {
        c.f64s(v);
    }
    c.u32(r.force.status);
    c.bool(r.force.status & STATUS_FAILSAFE != 0);
    c.string(id_bytes(&r.force.active.0));
}

/// `/track` message of `r` (CDR of `railcosim/msg/Track`).
pub fn track(out: &mut Vec<u8>, r: &Row) {
    let mut c = Cdr::begin(out);
    c.f64(r.t);
    c.f64(r.rail_z);
    c.u8(r.present);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f64_at(b: &[u8], i: usize) -> f64 {
        f64::from_le_bytes(b[i..i + 8].try_into().unwrap())
    }

    #[test]
    fn messages_follow_their_schemas_byte_for_byte() {
        for c in &CHANNELS[3..] {
            let v: serde_json::Value = serde_json::from_str(c.schema).expect(c.topic);
            assert_eq!(v["type"], "object");
        }
        for c in &CHANNELS[..3] {
            assert!(
                c.schema.lines().all(|l| !l.trim().is_empty()),
                "{}",
                c.topic
            );
        }
        let mut r = Row {
            t: 0.25,
            rail_z: -1e-3,
            present: 15,
            ..Default::default()
        };
        r.state.acc_vertical = [0.5, -1.5e-7, 2.0];
        r.state.disp_lateral = [0.0, 0.0, 3e-3];
        r.force = railcosim_msgs::DamperForce {
            force: [100.0, -200.0, 0.0, 1.0],
            status: STATUS_FAILSAFE,
            active: railcosim_msgs::SenderId::new("ctl-b").unwrap(),
            ..Default::default()
        };
        let mut b = Vec::new();
        carbody(&mut b, &r);
        // header, t, then az ay z y at cg, front, rear.
        assert_eq!(b.len(), 4 + 8 * 13);
        assert_eq!(f64_at(&b, 4), 0.25);
        assert_eq!(f64_at(&b, 4 + 8 + 32), -1.5e-7, "front az");
        assert_eq!(f64_at(&b, 4 + 8 + 64 + 24), 3e-3, "rear y");
        suspension(&mut b, &r);
        // t, six float64[4], then status (u32), failsafe (bool), active (string).
        let forces = 4 + 8 + 3 * 32;
        assert_eq!(f64_at(&b, forces + 8), -200.0);
        let status = 4 + 8 + 6 * 32;
        assert_eq!(&b[status..status + 5], &[1, 0, 0, 0, 1]);
        assert_eq!(&b[status + 8..status + 12], &6u32.to_le_bytes());
        assert_eq!(&b[status + 12..], b"ctl-b\0");
        track(&mut b, &r);
        assert_eq!((f64_at(&b, 12), b[20], b.len()), (-1e-3, 15, 21));
    }
}
