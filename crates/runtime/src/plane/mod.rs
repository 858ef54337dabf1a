//! The same-host data plane of a run (`run.data_plane`, by default wherever it can
//! carry the run; docs/cosim-protocol.md §5): each output port a [`Ring`] of fixed-size slots in a file
//! every node of the run maps, each node a [`Bell`] its producers ring. A message then
//! costs a copy and, when the reader sleeps, one futex wake, instead of a Zenoh delivery
//! through a socket and two or three thread wake-ups (the README's benchmark section has
//! the figures). Zenoh still carries everything else: the start barrier, liveliness,
//! control, events, queries, and every output too, for monitors.
//!
//! Why hand-written: a single-writer ring with per-reader sequences and a futex doorbell
//! is about 300 lines on `memmap2` and `libc`; the shared-memory transports at hand either
//! go through the same socket wake-ups per message (Zenoh's `shared-memory` feature passes
//! buffers by reference over its links) or bring their own service discovery and
//! resource files beside Zenoh's.

mod bell;
mod futex;
mod map;
pub mod ring;

pub use bell::{Bell, LOCKSTEP_SPIN};
pub use ring::{Ring, TooLarge};

use railcosim_msgs::MsgKind;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One output port's ring: the node that writes it and the nodes that read it, in
/// reader-index order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RingSpec {
    /// Writing node.
    pub source: String,
    /// Message kind of the port.
    pub kind: MsgKind,
    /// Reading nodes; a node's index here is its reader index.
    pub readers: Vec<String>,
}

impl RingSpec {
    /// The ring's file name in the plane's folder.
    pub fn file_name(&self) -> String {
        format!("{}.{}.ring", self.source, self.kind.port())
    }
}

/// File name of `node`'s doorbell in the plane's folder.
pub fn bell_file(node: &str) -> String {
    format!("{node}.bell")
}

/// The plane of one run: its folder and rings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlaneSpec {
    /// Folder of the ring and doorbell files (private to the run's user).
    pub dir: PathBuf,
    /// Every ring of the run.
    pub rings: Vec<RingSpec>,
}

/// One input a node reads from the plane.
pub struct PlaneInput {
    /// Kind of the input.
    pub kind: MsgKind,
    /// The writing node.
    pub source: String,
    /// The ring.
    pub ring: Ring,
    /// This node's reader index in it.
    pub reader: usize,
}

/// One output a node writes to the plane.
pub struct PlaneOutput {
    /// Kind of the output.
    pub kind: MsgKind,
    /// The ring.
    pub ring: Ring,
    /// Its readers, in reader-index order.
    pub readers: Vec<String>,
    /// Their doorbells, in the same order.
    pub bells: Vec<Bell>,
}

impl PlaneOutput {
    /// Rings every reader's doorbell (urgently: a reader waiting for a batch wakes too).
    pub fn ring_bells(&self, urgent: bool) {
        for b in &self.bells {
            if urgent {
                b.ring_urgent();
            } else {
                b.ring();
            }
        }
    }
}

/// The plane as one node sees it.
pub struct NodePlane {
    /// The node's own doorbell.
    pub bell: Arc<Bell>,
    /// Inputs read from rings.
    pub inputs: Vec<PlaneInput>,
    /// Outputs written to rings.
    pub outputs: Vec<PlaneOutput>,
}

fn in_dir(dir: &Path, name: &str, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", dir.join(name).display()))
}

impl PlaneSpec {
    /// Creates every ring and the doorbell of each of `nodes` (the launcher does, before
    /// any node starts, so no node can write or wait before its peers' files exist).
    pub fn create(&self, nodes: &[&str]) -> io::Result<()> {
        for r in &self.rings {
            let name = r.file_name();
            Ring::create(&self.dir.join(&name), r.readers.len())
                .map_err(|e| in_dir(&self.dir, &name, e))?;
        }
        for n in nodes {
            let name = bell_file(n);
            Bell::create(&self.dir.join(&name)).map_err(|e| in_dir(&self.dir, &name, e))?;
        }
        Ok(())
    }

    /// Opens the plane as `node`: its doorbell, the rings it reads and those it writes.
    pub fn open(&self, node: &str) -> io::Result<NodePlane> {
        let open_ring = |r: &RingSpec| {
            let name = r.file_name();
            Ring::open(&self.dir.join(&name)).map_err(|e| in_dir(&self.dir, &name, e))
        };
        let open_bell = |n: &str| {
            let name = bell_file(n);
            Bell::open(&self.dir.join(&name)).map_err(|e| in_dir(&self.dir, &name, e))
        };
        let mut plane = NodePlane {
            bell: Arc::new(open_bell(node)?),
            inputs: Vec::new(),
            outputs: Vec::new(),
        };
        for r in &self.rings {
            if let Some(reader) = r.readers.iter().position(|n| n == node) {
                plane.inputs.push(PlaneInput {
                    kind: r.kind,
                    source: r.source.clone(),
                    ring: open_ring(r)?,
                    reader,
                });
            }
            if r.source == node {
                plane.outputs.push(PlaneOutput {
                    kind: r.kind,
                    ring: open_ring(r)?,
                    readers: r.readers.clone(),
                    bells: r
                        .readers
                        .iter()
                        .map(|n| open_bell(n))
                        .collect::<io::Result<_>>()?,
                });
            }
        }
        Ok(plane)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::codec::{encoded_len, HEADER_LEN};
    use railcosim_msgs::{DamperCommand, DamperForce, PlantState, TrackIrregularity};

    #[test]
    fn every_hot_path_message_fits_a_slot() {
        let largest = [
            encoded_len::<TrackIrregularity>(),
            encoded_len::<PlantState>(),
            encoded_len::<DamperCommand>(),
            encoded_len::<DamperForce>(),
        ];
        for n in largest {
            assert!(n > HEADER_LEN && n + 4 <= ring::SLOT_BYTES, "{n} bytes");
        }
    }

    #[test]
    fn a_node_opens_what_it_reads_and_writes_and_its_readers_bells() {
        let dir = tempfile::tempdir().unwrap();
        let spec = PlaneSpec {
            dir: dir.path().to_path_buf(),
            rings: vec![
                RingSpec {
                    source: "plant".into(),
                    kind: MsgKind::State,
                    readers: vec!["damper".into(), "track".into()],
                },
                RingSpec {
                    source: "damper".into(),
                    kind: MsgKind::Force,
                    readers: vec!["plant".into()],
                },
            ],
        };
        spec.create(&["plant", "damper", "track"]).unwrap();
        let mut plant = spec.open("plant").unwrap();
        let mut track = spec.open("track").unwrap();
        assert_eq!(plant.inputs.len(), 1);
        assert_eq!(plant.outputs[0].readers, ["damper", "track"]);
        assert_eq!(track.inputs[0].reader, 1);
        let seen = track.bell.seen();
        assert!(plant.outputs[0].ring.try_push(b"state").unwrap());
        plant.outputs[0].ring_bells(false);
        assert_ne!(track.bell.seen(), seen, "the reader's bell rang");
        let mut buf = [0u8; 16];
        let input = &mut track.inputs[0];
        assert_eq!(input.ring.pop(input.reader, &mut buf), Some(5));
        assert!(
            spec.create(&["plant"]).is_err(),
            "files of a run are created once"
        );
        let e = spec.open("nobody").err().unwrap();
        assert!(e.to_string().contains("nobody.bell"), "{e}");
    }
}
