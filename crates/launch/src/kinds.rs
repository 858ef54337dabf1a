//! The node kinds a launch file may use, with their ports.

use railcosim_msgs::MsgKind;
use std::str::FromStr;

/// A node kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NodeKind {
    /// Track irregularity generator.
    Track,
    /// Vehicle plant.
    Plant,
    /// Damper actuator.
    Damper,
    /// Controller.
    Controller,
    /// Recorder.
    Recorder,
}

impl NodeKind {
    /// Every kind.
    pub const ALL: [NodeKind; 5] = [
        NodeKind::Track,
        NodeKind::Plant,
        NodeKind::Damper,
        NodeKind::Controller,
        NodeKind::Recorder,
    ];

    /// Name in launch files.
    pub fn name(self) -> &'static str {
        match self {
            NodeKind::Track => "track",
            NodeKind::Plant => "plant",
            NodeKind::Damper => "damper",
            NodeKind::Controller => "controller",
            NodeKind::Recorder => "recorder",
        }
    }

    /// Input ports the kind accepts (named by [`MsgKind::port`]).
    pub fn inputs(self) -> &'static [MsgKind] {
        match self {
            NodeKind::Track => &[],
            NodeKind::Plant => &[MsgKind::Track, MsgKind::Force],
            NodeKind::Damper => &[MsgKind::State, MsgKind::Command],
            NodeKind::Controller => &[MsgKind::State, MsgKind::Force],
            NodeKind::Recorder => &MsgKind::ALL,
        }
    }

    /// Inputs that must be wired.
    pub fn required_inputs(self) -> &'static [MsgKind] {
        match self {
            NodeKind::Track | NodeKind::Plant => &[],
            NodeKind::Damper | NodeKind::Controller | NodeKind::Recorder => &[MsgKind::State],
        }
    }

    /// Output ports.
    pub fn outputs(self) -> &'static [MsgKind] {
        match self {
            NodeKind::Track => &[MsgKind::Track],
            NodeKind::Plant => &[MsgKind::State],
            NodeKind::Damper => &[MsgKind::Force],
            NodeKind::Controller => &[MsgKind::Command],
            NodeKind::Recorder => &[],
        }
    }
}

impl FromStr for NodeKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let known: Vec<_> = Self::ALL.iter().map(|k| k.name()).collect();
                format!("unknown node kind {s:?} (known: {})", known.join(", "))
            })
    }
}
