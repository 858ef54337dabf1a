//! Deterministic, compact number text for the CSV and the MCAP JSON messages.

use std::fmt::Write;

/// Writes `v` as the shortest text that parses back to the same `f64`: plain decimal for
/// 0 and 1e-4 <= |v| < 1e16, scientific (`1.5e-7`) otherwise, `null` if not finite (JSON
/// has no NaN; the recorder only sees validated, finite inputs). Both forms are valid JSON
/// numbers and parse with Rust, Python and spreadsheets.
///
/// ```
/// let mut s = String::new();
/// railcosim_recorder::format::number(&mut s, 0.125);
/// s.push(' ');
/// railcosim_recorder::format::number(&mut s, -7.5e-9);
/// assert_eq!(s, "0.125 -7.5e-9");
/// ```
pub fn number(out: &mut String, v: f64) {
    let a = v.abs();
    let _ = if !v.is_finite() {
        out.write_str("null")
    } else if a == 0.0 || (1e-4..1e16).contains(&a) {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    };
}

/// Writes `[a,b,...]` with [`number`].
pub fn array(out: &mut String, vs: &[f64]) {
    out.push('[');
    for (i, v) in vs.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        number(out, *v);
    }
    out.push(']');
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
        ] {
            let mut s = String::new();
            number(&mut s, v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        let mut s = String::new();
        array(&mut s, &[1.0, f64::NAN]);
        assert_eq!(s, "[1,null]");
    }
}
