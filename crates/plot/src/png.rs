//! SVG to PNG with [`resvg`], text in the bundled DejaVu Sans (`fonts/DejaVuSans.ttf`,
//! licence in `fonts/LICENSE-DejaVu.txt`), so a machine without any system font renders
//! the labels. The figures ask for "Helvetica, Arial, sans-serif"; with no system fonts
//! loaded every family falls to the generic `sans-serif`, mapped here to DejaVu Sans.

use crate::PlotError;
use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

/// The bundled font (Bitstream Vera / DejaVu licence).
const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
/// Family name of [`FONT`].
const FAMILY: &str = "DejaVu Sans";
/// Pixels per SVG unit: 2 gives sharp lines and text when pasted into a report.
pub const PNG_SCALE: f32 = 2.0;

fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family(FAMILY);
        db.set_serif_family(FAMILY);
        Arc::new(db)
    })
    .clone()
}

/// Renders `svg` to PNG bytes at [`PNG_SCALE`] pixels per SVG unit.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, PlotError> {
    let bad = |why: String| PlotError::Render(why);
    let options = usvg::Options {
        fontdb: fonts(),
        font_family: FAMILY.into(),
        ..Default::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| bad(e.to_string()))?;
    let size = tree.size();
    let w = (size.width() * PNG_SCALE).ceil() as u32;
    let h = (size.height() * PNG_SCALE).ceil() as u32;
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1))
        .ok_or_else(|| bad(format!("cannot allocate a {w}x{h} image")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| bad(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_with_the_bundled_font() {
        let with = |text: &str| {
            let svg = format!(
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"80\" height=\"20\" font-family=\"Helvetica, Arial, sans-serif\"><text x=\"2\" y=\"15\" font-size=\"12\">{text}</text></svg>"
            );
            svg_to_png(&svg).unwrap()
        };
        let blank = with("");
        let text = with("Fig. 15");
        assert!(text.starts_with(b"\x89PNG"));
        // Glyphs add detail the compressor cannot remove: the image with text is larger.
        assert!(
            text.len() > blank.len() + 100,
            "{} vs {}",
            text.len(),
            blank.len()
        );
    }
}
