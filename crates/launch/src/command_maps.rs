//! The one planning-time check that controllers and dampers read commands alike.
//!
//! A controller resolves its levels (`"0.25A"`, `"1.5V"`) into normalised commands with
//! its `command_map`; a damper turns every normalised command back into volts with its own
//! (docs/damper-and-control.md §1.3). If the two maps differ, a level reaches the coil as
//! another current than the one written, silently. So every controller whose law uses a
//! map is compared with every damper whose model uses one: any controller of the file can
//! be made the active one by a live swap (docs/cosim-protocol.md §6), so wiring alone does
//! not say which pairs meet. Laws without a map (force-based laws, `passive`) and the
//! passive damper law (no command changes its force) take no part.

use crate::error::LaunchError;
use crate::plan::{NodeConfig, PlannedNode};

/// Refuses the first controller / damper pair (in name order) whose maps differ, naming
/// both nodes and both maps.
pub(crate) fn check_command_maps(file: &str, nodes: &[PlannedNode]) -> Result<(), LaunchError> {
    let dampers = nodes.iter().filter_map(|n| match &n.config {
        NodeConfig::Damper(d) => d.model.command_map().map(|m| (n, m)),
        _ => None,
    });
    for (damper, damper_map) in dampers {
        let controllers = nodes.iter().filter_map(|n| match &n.config {
            NodeConfig::Controller(s) => s.command_map().map(|m| (n, m)),
            _ => None,
        });
        for (controller, controller_map) in controllers {
            if controller_map != damper_map {
                return Err(LaunchError::node(
                    file,
                    &controller.name,
                    Some("config.command_map"),
                    format!(
                        "command maps disagree: controller '{}' resolves its levels with \
                         {controller_map} but damper '{}' turns commands into volts with \
                         {damper_map}; give both the same command_map",
                        controller.name, damper.name
                    ),
                ));
            }
        }
    }
    Ok(())
}
