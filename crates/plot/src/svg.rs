//! Low-level SVG text helpers.

use std::fmt::Write;

/// Escapes text for element content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => {}
            c => out.push(c),
        }
    }
    out
}

/// Writes `v` with two decimals (pixel coordinates), printing `-0.00` as `0.00`.
pub(crate) fn px(out: &mut String, v: f64) {
    let v = if v.abs() < 0.005 { 0.0 } else { v };
    let _ = write!(out, "{v:.2}");
}

/// `<text>` element.
pub(crate) struct Text<'a> {
    pub x: f64,
    pub y: f64,
    pub size: f64,
    pub anchor: &'a str,
    pub rotate: bool,
    pub bold: bool,
    pub body: &'a str,
}

impl Text<'_> {
    pub(crate) fn write(&self, out: &mut String) {
        out.push_str("<text x=\"");
        px(out, self.x);
        out.push_str("\" y=\"");
        px(out, self.y);
        let _ = write!(
            out,
            "\" font-size=\"{}\" text-anchor=\"{}\"",
            self.size, self.anchor
        );
        if self.bold {
            out.push_str(" font-weight=\"bold\"");
        }
        if self.rotate {
            out.push_str(" transform=\"rotate(-90 ");
            px(out, self.x);
            out.push(' ');
            px(out, self.y);
            out.push_str(")\"");
        }
        out.push('>');
        out.push_str(&escape(self.body));
        out.push_str("</text>\n");
    }
}

/// `<line>` element.
pub(crate) fn line(out: &mut String, x1: f64, y1: f64, x2: f64, y2: f64, stroke: &str, width: f64) {
    out.push_str("<line x1=\"");
    px(out, x1);
    out.push_str("\" y1=\"");
    px(out, y1);
    out.push_str("\" x2=\"");
    px(out, x2);
    out.push_str("\" y2=\"");
    px(out, y2);
    let _ = writeln!(out, "\" stroke=\"{stroke}\" stroke-width=\"{width}\"/>");
}

/// `<rect>` element.
pub(crate) fn rect(out: &mut String, x: f64, y: f64, w: f64, h: f64, attrs: &str) {
    out.push_str("<rect x=\"");
    px(out, x);
    out.push_str("\" y=\"");
    px(out, y);
    out.push_str("\" width=\"");
    px(out, w);
    out.push_str("\" height=\"");
    px(out, h);
    let _ = writeln!(out, "\" {attrs}/>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"
        );
        assert_eq!(escape("F [N]\u{1}"), "F [N]");
        let mut s = String::new();
        px(&mut s, -0.001);
        assert_eq!(s, "0.00");
    }
}
