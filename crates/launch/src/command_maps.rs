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
use crate::plan::PlannedNode;
use railcosim_msgs::MsgKind;

/// Refuses the first command writer / reader pair (in name order) whose maps differ,
/// naming both nodes and both maps. Writers are the nodes that publish commands (the
/// controllers), readers those that take them and turn them into volts (the dampers; the
/// recorder takes commands but has no map); each kind's crate says which map its
/// configuration uses ([`railcosim_runtime::NodeType::command_map`]).
pub(crate) fn check_command_maps(file: &str, nodes: &[PlannedNode]) -> Result<(), LaunchError> {
    let with_map = |port: fn(&PlannedNode) -> bool| {
        nodes
            .iter()
            .filter(move |&n| port(n))
            .filter_map(|n| n.config.command_map().map(|m| (n, m)))
    };
    let readers = with_map(|n| n.kind.inputs().contains(&MsgKind::Command));
    for (reader, reader_map) in readers {
        let writers = with_map(|n| n.kind.outputs().contains(&MsgKind::Command));
        for (writer, writer_map) in writers {
            if writer_map != reader_map {
                return Err(LaunchError::node(
                    file,
                    &writer.name,
                    Some("config.command_map"),
                    format!(
                        "command maps disagree: {} '{}' resolves its levels with \
                         {writer_map} but {} '{}' turns commands into volts with \
                         {reader_map}; give both the same command_map",
                        writer.kind.name(),
                        writer.name,
                        reader.kind.name(),
                        reader.name
                    ),
                ));
            }
        }
    }
    Ok(())
}
