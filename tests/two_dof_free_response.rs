//! Physics of the backbone's plant: the 2-DOF passive half vehicle released from a small
//! carbody displacement, with the secondary damper in the damper node (the co-simulation
//! path, one-tick coupling), decays, and its bounce mode matches docs/vehicle-model.md §5
//! (f_n = 1.066 Hz, zeta = 0.073) within 1 %.

use railcosim_damper::{DamperConfig, DamperModelConfig, DamperNode};
use railcosim_msgs::{MsgKind, SenderId};
use railcosim_plant::{PlantModelConfig, PlantNode};
use railcosim_runtime::inproc::{self, InprocNode};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, RunClock, TickCtx};
use std::sync::{Arc, Mutex};

/// Captures the carbody displacement of every tick.
struct Probe(Arc<Mutex<Vec<f64>>>);

impl Node for Probe {
    fn kind(&self) -> &'static str {
        "probe"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[]
    }
    fn init(&mut self, _: &TickCtx, _: &mut Outbox) -> Result<(), NodeError> {
        Ok(())
    }
    fn step(&mut self, _: &TickCtx, inbox: &Inbox, _: &mut Outbox) -> Result<(), NodeError> {
        if let Some(s) = inbox.state {
            self.0.lock().unwrap().push(s.body.disp_vertical[0]);
        }
        Ok(())
    }
}

fn free_response(z0: f64, internal: bool) -> Vec<f64> {
    let trace = Arc::new(Mutex::new(Vec::new()));
    let plant = PlantNode::new(
        &PlantModelConfig::TwoDof {
            nonlinear: true,
            substeps: 1,
            z_c0: z0,
            z_b0: 0.0,
            internal_damper: internal,
        },
        1.0,
    )
    .unwrap();
    let damper = DamperNode::new(&DamperConfig {
        model: DamperModelConfig::default(),
        ..Default::default()
    })
    .unwrap();
    let mut nodes = vec![
        InprocNode {
            name: "plant".into(),
            sender: SenderId::new("plant").unwrap(),
            node: Box::new(plant),
            sources: vec![(MsgKind::Force, vec![1])],
        },
        InprocNode {
            name: "damper".into(),
            sender: SenderId::new("damper").unwrap(),
            node: Box::new(damper),
            sources: vec![(MsgKind::State, vec![0])],
        },
        InprocNode {
            name: "probe".into(),
            sender: SenderId::new("probe").unwrap(),
            node: Box::new(Probe(trace.clone())),
            sources: vec![(MsgKind::State, vec![0])],
        },
    ];
    inproc::run(
        &mut nodes,
        RunClock::new(1e-3, 8.0),
        &[],
        &mut |_| {},
        &mut |_| {},
    )
    .unwrap();
    let v = trace.lock().unwrap().clone();
    v
}

/// (undamped frequency [Hz], damping ratio) from successive maxima after `skip` samples.
fn identify(z: &[f64], dt: f64, skip: usize) -> (f64, f64) {
    let mut peaks = Vec::new();
    for i in skip.max(1)..z.len() - 1 {
        if z[i] > z[i - 1] && z[i] >= z[i + 1] && z[i] > 0.0 {
            // Parabolic refinement of the peak time and height.
            let (a, b, c) = (z[i - 1], z[i], z[i + 1]);
            let d = 0.5 * (a - c) / (a - 2.0 * b + c);
            peaks.push(((i as f64 + d) * dt, b - 0.25 * (a - c) * d));
        }
    }
    assert!(peaks.len() >= 4, "too few peaks: {peaks:?}");
    let n = peaks.len() - 1;
    let td = (peaks[n].0 - peaks[0].0) / n as f64;
    let delta = (peaks[0].1 / peaks[n].1).ln() / n as f64;
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    let fd = 1.0 / td;
    (fd / (1.0 - zeta * zeta).sqrt(), zeta)
}

#[test]
fn bounce_frequency_and_damping_match_the_spec() {
    let z = free_response(0.5e-3, false);
    // It decays: the last second is far below the release amplitude.
    let tail = z[z.len() - 1000..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(tail < 0.05 * 0.5e-3, "no decay: {tail}");
    let (f, zeta) = identify(&z, 1e-3, 1000);
    eprintln!("co-simulated 2-DOF: f_n = {f:.4} Hz, zeta = {zeta:.4}");
    assert!((f / 1.066 - 1.0).abs() < 0.01, "f_n = {f}");
    assert!((zeta / 0.073 - 1.0).abs() < 0.01, "zeta = {zeta}");
}

#[test]
fn coupling_delay_is_small_against_the_monolithic_reference() {
    // The damper inside the plant step (no delay) against the damper node (one tick).
    let a = free_response(0.5e-3, true);
    let b = free_response(0.5e-3, false);
    let (fa, za) = identify(&a, 1e-3, 1000);
    let (fb, zb) = identify(&b, 1e-3, 1000);
    eprintln!(
        "monolithic f_n = {fa:.5} Hz zeta = {za:.5}; co-simulated f_n = {fb:.5} Hz zeta = {zb:.5}"
    );
    assert!((fa / fb - 1.0).abs() < 2e-3);
    assert!((za / zb - 1.0).abs() < 2e-2);
}
