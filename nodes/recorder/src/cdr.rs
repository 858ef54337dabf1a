//! Little-endian CDR (the ROS 2 wire format, XCDR1 as `rmw` writes it) for the per-tick MCAP
//! messages, whose schemas are ROS 2 `.msg` text (`ros2msg`): Foxglove and the ROS 2 tools
//! decode and plot them with no plug-in.
//!
//! Why binary and why by hand: a tick's three messages hold 40 `f64`s; as JSON text each
//! needs a shortest round-trip decimal formatted, as CDR it is a copy of its eight bytes. CDR for these fixed layouts is five rules
//! (4-byte encapsulation header `00 01 00 00`, little-endian primitives aligned to their size
//! counted from the end of that header, fixed arrays without length, strings as `u32` length
//! including the terminating NUL, then the bytes and the NUL), too little for a serialisation
//! crate and its derive.

/// Writes one CDR message into a reused buffer (no allocation once the buffer has grown).
///
/// ```
/// let mut buf = Vec::new();
/// let mut c = railcosim_recorder::cdr::Cdr::begin(&mut buf);
/// c.u8(7);
/// c.f64(1.5); // aligned to 8 after the 4-byte header
/// assert_eq!(&buf[..5], &[0, 1, 0, 0, 7]);
/// assert_eq!(buf.len(), 4 + 8 + 8);
/// assert_eq!(&buf[12..], &1.5f64.to_le_bytes());
/// ```
pub struct Cdr<'a> {
    buf: &'a mut Vec<u8>,
}

/// Encapsulation header: CDR, little-endian, no options.
const HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl<'a> Cdr<'a> {
    /// Empties `buf` and writes the encapsulation header.
    pub fn begin(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&HEADER);
        Self { buf }
    }

    fn align(&mut self, n: usize) {
        let pad = (n - (self.buf.len() - HEADER.len()) % n) % n;
        self.buf.extend_from_slice(&[0u8; 8][..pad]);
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A fixed-size `float64[N]` (no length on the wire).
    pub fn f64s(&mut self, vs: &[f64]) {
        for &v in vs {
            self.f64(v);
        }
    }

    /// A `uint8`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `bool` (one byte, 0 or 1).
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// A `string` from its bytes (which must hold no NUL).
    pub fn string(&mut self, bytes: impl ExactSizeIterator<Item = u8>) {
        self.align(4);
        let n = bytes.len() as u32 + 1;
        self.buf.extend_from_slice(&n.to_le_bytes());
        self.buf.extend(bytes);
        self.buf.push(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_the_end_of_the_header() {
        let mut b = Vec::new();
        let mut c = Cdr::begin(&mut b);
        c.u8(1);
        c.bool(true);
        c.string(b"ab".iter().copied());
        c.f64(-2.0);
        // header | u8 bool pad pad | len=3 | 'a' 'b' NUL | pad to 16 | f64
        assert_eq!(&b[4..8], &[1, 1, 0, 0]);
        assert_eq!(&b[8..12], &3u32.to_le_bytes());
        assert_eq!(&b[12..15], b"ab\0");
        assert_eq!(b.len(), 4 + 16 + 8);
        assert_eq!(&b[20..], &(-2.0f64).to_le_bytes());
    }
}
