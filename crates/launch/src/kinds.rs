//! The registry of node kinds a launch file may use.
//!
//! Each kind is defined by its own crate as a [`NodeType`] (name, ports, capabilities,
//! configuration type, build; `crates/runtime/src/kind.rs`). The registry below lists them,
//! one line each, and generates [`NodeKind`] and [`NodeConfig`] from that list, so that the
//! planner, the launcher, both runners and `describe` loop over the kinds instead of
//! matching on them. A new node kind is its crate plus one line here
//! (docs/cosim-protocol.md §9).

use railcosim_msgs::{CommandMap, MsgKind};
use railcosim_runtime::kind::{BuildEnv, ConfigError, NodeSpec, NodeType};
use railcosim_runtime::{Node, NodeError};
use std::str::FromStr;
use std::time::Duration;

/// Generates [`NodeKind`] (one variant per line) and [`NodeConfig`] (the kind's config
/// type in each variant), and dispatches the [`NodeType`] functions over them.
macro_rules! registry {
    ($($(#[$doc:meta])* $kind:ident => $ty:ty,)+) => {
        /// A node kind: one line of the registry.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum NodeKind {
            $($(#[$doc])* $kind,)+
        }

        /// A node's parsed configuration: its kind's [`NodeType::Config`].
        #[derive(Debug, Clone, PartialEq)]
        pub enum NodeConfig {
            $($(#[$doc])* $kind(<$ty as NodeType>::Config),)+
        }

        impl NodeKind {
            /// Every kind, in registry order.
            pub const ALL: &'static [NodeKind] = &[$(NodeKind::$kind,)+];

            /// Name, ports and capabilities, as the kind's crate defines them.
            pub fn spec(self) -> NodeSpec {
                match self {
                    $(NodeKind::$kind => <$ty as NodeType>::SPEC,)+
                }
            }

            /// Parses a `[nodes.<name>.config]` table of this kind.
            pub fn parse(self, table: &toml::Table) -> Result<NodeConfig, ConfigError> {
                match self {
                    $(NodeKind::$kind => <$ty as NodeType>::parse(table).map(NodeConfig::$kind),)+
                }
            }

            /// Rewrites a config table of this kind into its passive-suspension baseline.
            pub fn passive_baseline(self, table: &mut toml::Table) {
                match self {
                    $(NodeKind::$kind => <$ty as NodeType>::passive_baseline(table),)+
                }
            }
        }

        impl NodeConfig {
            /// Builds the model.
            pub fn build(&self, env: &BuildEnv) -> Result<Box<dyn Node>, NodeError> {
                match self {
                    $(NodeConfig::$kind(c) => <$ty as NodeType>::build(c, env),)+
                }
            }

            /// The command map the node resolves or reads commands with, if any.
            pub fn command_map(&self) -> Option<&CommandMap> {
                match self {
                    $(NodeConfig::$kind(c) => <$ty as NodeType>::command_map(c),)+
                }
            }

            /// How long the node process keeps serving after the run's end.
            pub fn linger(&self) -> Duration {
                match self {
                    $(NodeConfig::$kind(c) => <$ty as NodeType>::linger(c),)+
                }
            }
        }
    };
}

registry! {
    /// Track irregularity generator.
    Track => railcosim_track::TrackKind,
    /// Vehicle plant.
    Plant => railcosim_plant::PlantKind,
    /// Damper actuator.
    Damper => railcosim_damper::DamperKind,
    /// Controller.
    Controller => railcosim_controller::ControllerKind,
    /// Recorder.
    Recorder => railcosim_recorder::RecorderKind,
}

impl NodeKind {
    /// Name in launch files.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Input ports the kind accepts (named by [`MsgKind::port`]).
    pub fn inputs(self) -> &'static [MsgKind] {
        self.spec().inputs
    }

    /// Inputs that must be wired.
    pub fn required_inputs(self) -> &'static [MsgKind] {
        self.spec().required_inputs
    }

    /// Output ports.
    pub fn outputs(self) -> &'static [MsgKind] {
        self.spec().outputs
    }

    /// Names of the kinds that have capability `has`, e.g. "controller" for
    /// `|c| c.joinable` (for error messages).
    pub fn names_with(has: impl Fn(&railcosim_runtime::Capabilities) -> bool) -> String {
        let names: Vec<_> = Self::ALL
            .iter()
            .filter(|k| has(&k.spec().caps))
            .map(|k| k.name())
            .collect();
        names.join(" or ")
    }
}

impl FromStr for NodeKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let known: Vec<_> = Self::ALL.iter().map(|k| k.name()).collect();
                format!("unknown node kind {s:?} (known: {})", known.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The registry and the node models agree: every kind's model reports the spec's name
    /// and ports, and every name parses back to its kind.
    #[test]
    fn every_kind_builds_a_model_that_matches_its_spec() {
        let dir = tempfile::tempdir().expect("temp dir");
        let meta = serde_json::Value::Null;
        for &kind in NodeKind::ALL {
            assert_eq!(kind.name().parse::<NodeKind>(), Ok(kind));
            let config = kind.parse(&toml::Table::new()).expect("default config");
            let inputs: Vec<_> = kind
                .spec()
                .required_inputs
                .iter()
                .map(|k| (*k, "src".to_owned()))
                .collect();
            let env = BuildEnv {
                speed_mps: 20.0,
                duration_s: 1.0,
                seed: 1,
                end_tick: 1000,
                settle_s: 0.0,
                inputs: &inputs,
                out_dir: dir.path(),
                meta: &meta,
            };
            let model = config.build(&env).expect("default model");
            assert_eq!(model.kind(), kind.name());
            assert_eq!(model.inputs(), kind.inputs());
            assert_eq!(model.outputs(), kind.outputs());
            for req in kind.required_inputs() {
                assert!(
                    kind.inputs().contains(req),
                    "{}: required {req} is not an input",
                    kind.name()
                );
            }
        }
    }

    #[test]
    fn unknown_kind_lists_the_registry() {
        let e = "tram".parse::<NodeKind>().unwrap_err();
        assert!(
            e.starts_with("unknown node kind \"tram\" (known: track, plant, "),
            "{e}"
        );
        assert!(NodeKind::ALL.iter().all(|k| e.contains(k.name())), "{e}");
        assert_eq!(NodeKind::names_with(|c| c.joinable), "controller");
    }
}
