//! `--plot DIR` writes the paper's figures as SVG and PNG with their data as CSV
//! (crates/plot/src/png.rs renders the SVG with resvg and the bundled font).

mod common;
use common::*;

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// `width="W" height="H"` of the root `<svg>` element.
fn svg_size(svg: &str) -> (u32, u32) {
    let attr = |name: &str| -> u32 {
        let key = format!(" {name}=\"");
        let at = svg.find(&key).unwrap() + key.len();
        let end = at + svg[at..].find('"').unwrap();
        svg[at..end].parse().unwrap()
    };
    (attr("width"), attr("height"))
}

#[test]
fn damper_hysteresis_plot_dir_has_svg_png_and_csv() {
    let dir = scratch("fig15");
    let out = dir.join("figures");
    let o = railcosim(&["damper", "hysteresis", "--plot", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("fig15-hysteresis.svg")).unwrap();
    let png = std::fs::read(out.join("fig15-hysteresis.png")).unwrap();
    let (w, h) = svg_size(&svg);
    // Two pixels per SVG unit.
    assert_eq!(png_size(&png), (2 * w, 2 * h));
    let csv = std::fs::read_to_string(out.join("fig15-hysteresis.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.contains(','), "{header}");
    let rows = lines.filter(|l| !l.trim().is_empty()).count();
    assert!(rows > 100, "{rows} rows");
}
