//! The Foxglove channels of a run: topics, their JSON schemas, and the JSON message of
//! each from the run's Zenoh samples (pure: bytes in, bytes out, no I/O, no clock).
//!
//! | topic | from | content |
//! |---|---|---|
//! | `/carbody/acceleration` | the plant's `state` | vertical and lateral carbody acceleration at `cg`, `front`, `rear` (the recorder's point names) [m/s^2] |
//! | `/damper/force` | the damper's `force` | force per damper [N], the command applied [-], fail-safe flag, the active controller |
//! | `/controller/active` | the damper's `force` | the controller the damper obeys (on change and once a simulated second) |
//! | `/ride/indices` | `recorder/indices` | the recorder's windowed ride indices ([`LiveWindow`]) as it publishes them |
//!
//! Points and corners are named fields (`vertical.cg`, `force.front_left`), so a Foxglove
//! Plot panel takes a path such as `/carbody/acceleration.vertical.front`. Every message
//! carries the run's `tick` and simulated time `t` [s]; the WebSocket log time of each
//! message is that simulated time ([`log_time_ns`]), so Foxglove's timeline is the run's.
//!
//! The plant state carries no pitch or roll acceleration (the recorder records none
//! either); pitch shows as the difference of `vertical.front` and `vertical.rear`.

use railcosim_msgs::codec::decode;
use railcosim_msgs::{DamperForce, Envelope, PlantState, CORNERS, POINTS};
use railcosim_recorder::live::LiveWindow;
use railcosim_recorder::POINT_NAMES;
use serde_json::{json, Map, Value};

/// Carbody accelerations.
pub const ACC: &str = "/carbody/acceleration";
/// Damper forces and commands.
pub const DAMPER: &str = "/damper/force";
/// Active controller.
pub const ACTIVE: &str = "/controller/active";
/// Windowed ride indices.
pub const INDICES: &str = "/ride/indices";

/// Damper corner names, in [`railcosim_msgs::CORNERS`] order (0 front-left ... 3 rear-right).
pub const CORNER_NAMES: [&str; CORNERS] = ["front_left", "front_right", "rear_left", "rear_right"];

/// The bits of `DamperForce::status` that mean fail-safe.
const FAILSAFE: u32 = railcosim_msgs::force::STATUS_FAILSAFE;

/// Why a sample was not forwarded.
#[derive(Debug)]
pub enum Rejected {
    /// Not a record of the expected message (wrong length, kind, schema version, NaN).
    Decode(railcosim_msgs::DecodeError),
    /// Not the recorder's live-window JSON.
    Json(serde_json::Error),
}

impl std::fmt::Display for Rejected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejected::Decode(e) => write!(f, "{e}"),
            Rejected::Json(e) => write!(f, "not a live window: {e}"),
        }
    }
}

impl From<railcosim_msgs::DecodeError> for Rejected {
    fn from(e: railcosim_msgs::DecodeError) -> Self {
        Rejected::Decode(e)
    }
}

impl From<serde_json::Error> for Rejected {
    fn from(e: serde_json::Error) -> Self {
        Rejected::Json(e)
    }
}

/// Log time of simulated time `t` [s]: nanoseconds since the Unix epoch as Foxglove reads
/// it, i.e. the run's simulated time counted from 1970-01-01 (0 for a negative or NaN t).
pub fn log_time_ns(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}

fn tick_and_time() -> Value {
    json!({
        "tick": {"type": "integer", "minimum": 0, "description": "run tick"},
        "t": {"type": "number", "description": "simulated time [s]"}
    })
}

/// A schema object with one number property per name.
fn named_numbers(names: &[&str], description: &str) -> Value {
    let props: Map<String, Value> = names
        .iter()
        .map(|n| (n.to_string(), json!({"type": "number"})))
        .collect();
    json!({"type": "object", "properties": props, "required": names, "description": description})
}

fn object(title: &str, extra: Value, required: &[&str]) -> Value {
    let mut props = tick_and_time();
    if let (Some(p), Some(e)) = (props.as_object_mut(), extra.as_object()) {
        p.extend(e.clone());
    }
    let mut req = vec!["tick", "t"];
    req.extend_from_slice(required);
    json!({"$schema": "https://json-schema.org/draft/2020-12/schema", "title": title,
           "type": "object", "properties": props, "required": req})
}

fn acceleration_schema() -> Value {
    object(
        "Carbody acceleration",
        json!({
            "vertical": named_numbers(&POINT_NAMES, "vertical acceleration, up positive [m/s^2]"),
            "lateral": named_numbers(&POINT_NAMES, "lateral acceleration at floor level, left positive [m/s^2]"),
        }),
        &["vertical", "lateral"],
    )
}

fn damper_schema() -> Value {
    object(
        "Secondary vertical MR damper forces",
        json!({
            "force": named_numbers(&CORNER_NAMES, "force per damper, tension positive [N]"),
            "command": named_numbers(&CORNER_NAMES, "command applied per damper (after clamping or fail-safe), 0..1 of the full current [-]"),
            "failsafe": {"type": "boolean", "description": "the damper node applies its fail-safe command"},
            "active": {"type": "string", "description": "controller the damper obeys"},
        }),
        &["force", "command", "failsafe", "active"],
    )
}

fn active_schema() -> Value {
    object(
        "Active controller",
        json!({"active": {"type": "string", "description": "controller the damper obeys"}}),
        &["active"],
    )
}

fn indices_schema() -> Value {
    let sperling = json!({"type": "object", "properties": {
        "ride_quality": {"type": "number"}, "ride_comfort": {"type": "number"}}});
    let point = json!({"type": "object", "properties": {
        "point": {"type": "string", "enum": POINT_NAMES},
        "rms_vertical": {"type": "number", "description": "rms vertical acceleration [m/s^2]"},
        "rms_lateral": {"type": "number", "description": "rms lateral acceleration [m/s^2]"},
        "sperling_vertical": sperling, "sperling_lateral": sperling,
        "a_w_vertical_wk": {"type": "number", "description": "ISO 2631-1 a_w vertical, Wk [m/s^2]"},
        "a_w_lateral_wd": {"type": "number", "description": "ISO 2631-1 a_w lateral, Wd [m/s^2]"},
        "cc_z": {"type": "number", "description": "EN 12299 C_cz [m/s^2]"},
        "n_mv": {"type": ["number", "null"], "description": "EN 12299 N_MV (null before the first 5 s block)"}
    }, "required": ["point"]});
    object(
        "Windowed ride indices (recorder)",
        json!({
            "window_s": {"type": "number", "description": "window length [s]"},
            "settle_s": {"type": "number", "description": "settling time before the first window [s]"},
            "points": {"type": "array", "items": point, "description": "indices per carbody point (cg, front, rear)"},
        }),
        &["window_s", "settle_s", "points"],
    )
}

/// `(topic, schema name, JSON schema)` of every channel.
pub fn schemas() -> [(&'static str, &'static str, Value); 4] {
    [
        (ACC, "railcosim.CarbodyAcceleration", acceleration_schema()),
        (DAMPER, "railcosim.DamperForce", damper_schema()),
        (ACTIVE, "railcosim.ActiveController", active_schema()),
        (INDICES, "railcosim.LiveWindow", indices_schema()),
    ]
}

fn named<const N: usize>(names: &[&str; N], values: &[f64; N]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect(),
    )
}

/// A decoded plant state sample.
#[derive(Debug, Clone, Copy)]
pub struct State {
    /// Tick.
    pub tick: u64,
    /// Simulated time [s].
    pub t: f64,
    vertical: [f64; POINTS],
    lateral: [f64; POINTS],
}

impl State {
    /// Decodes a plant state sample (the codec checks kind, version and finiteness).
    pub fn decode(payload: &[u8]) -> Result<Self, Rejected> {
        let e: Envelope<PlantState> = decode(payload)?;
        Ok(State {
            tick: e.header.tick,
            t: e.body.t,
            vertical: e.body.acc_vertical,
            lateral: e.body.acc_lateral,
        })
    }

    /// The `/carbody/acceleration` JSON.
    pub fn message(&self) -> Vec<u8> {
        json!({"tick": self.tick, "t": self.t,
               "vertical": named(&POINT_NAMES, &self.vertical),
               "lateral": named(&POINT_NAMES, &self.lateral)})
        .to_string()
        .into_bytes()
    }
}

/// A decoded damper force sample.
#[derive(Debug, Clone)]
pub struct Damper {
    /// Tick.
    pub tick: u64,
    /// Active controller.
    pub active: String,
    force: DamperForce,
}

impl Damper {
    /// Decodes a damper force sample.
    pub fn decode(payload: &[u8]) -> Result<Self, Rejected> {
        let e: Envelope<DamperForce> = decode(payload)?;
        Ok(Damper {
            tick: e.header.tick,
            active: e.body.active.as_string(),
            force: e.body,
        })
    }

    /// The `/damper/force` JSON at simulated time `t` [s] (the force carries a tick, no time).
    pub fn message(&self, t: f64) -> Vec<u8> {
        json!({"tick": self.tick, "t": t,
               "force": named(&CORNER_NAMES, &self.force.force),
               "command": named(&CORNER_NAMES, &self.force.command),
               "failsafe": self.force.status & FAILSAFE != 0,
               "active": self.active})
        .to_string()
        .into_bytes()
    }
}

/// `/controller/active`.
pub fn active(tick: u64, t: f64, name: &str) -> Vec<u8> {
    json!({"tick": tick, "t": t, "active": name})
        .to_string()
        .into_bytes()
}

/// `/ride/indices`: the recorder's JSON as published once it decodes as a [`LiveWindow`];
/// returns its simulated time [s] with it.
pub fn indices(payload: &[u8]) -> Result<(f64, Vec<u8>), Rejected> {
    let w: LiveWindow = serde_json::from_slice(payload)?;
    Ok((w.t, payload.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::codec::encode_to_vec;
    use railcosim_msgs::SenderId;

    fn sender(name: &str) -> SenderId {
        SenderId::new(name).unwrap()
    }

    fn json(bytes: &[u8]) -> Value {
        serde_json::from_slice(bytes).unwrap()
    }

    #[test]
    fn a_state_sample_becomes_its_acceleration_message_with_its_tick() {
        let s = PlantState {
            t: 1.234,
            acc_vertical: [0.1, -0.2, 0.3],
            acc_lateral: [0.0, 0.5, -0.5],
            ..PlantState::default()
        };
        let st = State::decode(&encode_to_vec(&Envelope::new(1234, sender("plant"), s))).unwrap();
        let v = json(&st.message());
        assert_eq!(
            (v["tick"].as_u64(), v["t"].as_f64()),
            (Some(1234), Some(1.234))
        );
        assert_eq!(
            v["vertical"],
            json!({"cg": 0.1, "front": -0.2, "rear": 0.3})
        );
        assert_eq!(v["lateral"]["rear"], -0.5);
        assert_eq!(log_time_ns(st.t), 1_234_000_000);
    }

    #[test]
    fn a_force_sample_becomes_its_damper_message_and_is_no_state() {
        let f = DamperForce {
            force: [100.0, -50.0, 0.0, 1.0],
            command: [0.2, 0.2, 1.0, 0.0],
            active: sender("sa-c"),
            status: FAILSAFE,
        };
        let bytes = encode_to_vec(&Envelope::new(500, sender("damper"), f));
        let d = Damper::decode(&bytes).unwrap();
        let v = json(&d.message(0.5));
        assert_eq!((d.tick, d.active.as_str()), (500, "sa-c"));
        assert_eq!(v["force"]["front_right"], -50.0);
        assert_eq!(v["command"]["rear_left"], 1.0);
        assert_eq!(
            (v["failsafe"].as_bool(), v["t"].as_f64()),
            (Some(true), Some(0.5))
        );
        assert_eq!(json(&active(500, 0.5, "sa-c"))["active"], "sa-c");
        // A force sample is not a state: refused, not misread; garbage likewise.
        assert!(matches!(State::decode(&bytes), Err(Rejected::Decode(_))));
        assert!(Damper::decode(b"garbage").is_err());
    }

    #[test]
    fn only_a_live_window_is_forwarded_as_indices() {
        assert!(matches!(indices(b"{\"tick\": 3}"), Err(Rejected::Json(_))));
        assert!(indices(b"not json").is_err());
        let w = br#"{"tick": 6999, "t": 6.999, "window_s": 5.0, "settle_s": 1.5, "points": []}"#;
        let (t, msg) = indices(w).unwrap();
        assert_eq!((t, msg.as_slice()), (6.999, &w[..]));
    }

    #[test]
    fn every_schema_parses_as_an_object_requiring_tick_and_time_and_matches_its_message() {
        let st = State::decode(&encode_to_vec(&Envelope::new(
            7,
            sender("plant"),
            PlantState::default(),
        )))
        .unwrap();
        let d = Damper::decode(&encode_to_vec(&Envelope::new(
            7,
            sender("damper"),
            DamperForce::default(),
        )))
        .unwrap();
        let messages = [st.message(), d.message(0.007), active(7, 0.007, "x")];
        for ((topic, name, s), msg) in schemas().into_iter().zip(messages.iter().map(|m| json(m))) {
            let s: Value = serde_json::from_str(&s.to_string()).unwrap();
            assert!(topic.starts_with('/') && name.starts_with("railcosim."));
            assert_eq!(s["type"], "object");
            assert_eq!(s["properties"]["tick"]["type"], "integer", "{topic}");
            let required = s["required"].as_array().unwrap();
            for r in required {
                let key = r.as_str().unwrap();
                assert!(!msg[key].is_null(), "{topic}: message lacks required {key}");
                assert!(
                    s["properties"][key].is_object(),
                    "{topic}: {key} undescribed"
                );
            }
            for (k, _) in msg.as_object().unwrap() {
                assert!(
                    s["properties"][k].is_object(),
                    "{topic}: {k} not in the schema"
                );
            }
        }
        assert_eq!(schemas()[3].0, INDICES);
    }
}
