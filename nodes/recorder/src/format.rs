//! Deterministic, compact number text for the CSV.

/// Writes `v` as the shortest text that parses back to the same `f64` (Ryu, through the
/// `ryu` crate, about 3x faster than `std`'s `Display`, which matters at 42 numbers a tick):
/// plain decimal for 1e-5 <= |v| < 1e16 (integral values without `.0`: `0`, `-3`),
/// scientific (`1.5e-7`) otherwise, `null` if not finite (JSON has no NaN; the recorder only
/// sees validated, finite inputs). Both forms are valid JSON numbers and parse with Rust,
/// Python and spreadsheets; the text depends on the value only, so identical runs give
/// byte-identical files.
///
/// ```
/// let mut s = String::new();
/// railcosim_recorder::format::number(&mut s, 0.125);
/// s.push(' ');
/// railcosim_recorder::format::number(&mut s, -7.5e-9);
/// s.push(' ');
/// railcosim_recorder::format::number(&mut s, 2.0);
/// assert_eq!(s, "0.125 -7.5e-9 2");
/// ```
pub fn number(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str("null");
        return;
    }
    let mut b = ryu::Buffer::new();
    let t = b.format_finite(v);
    out.push_str(t.strip_suffix(".0").unwrap_or(t));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_stays_short() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-4,
            9.99e-5,
            1.2345678901234567e-300,
            6.02e23,
            -3.5,
            1e16,
            123456.789,
            1e-5,
            -2.0,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let mut s = String::new();
            number(&mut s, v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        let mut s = String::new();
        number(&mut s, f64::NAN);
        assert_eq!(s, "null");
    }
}
