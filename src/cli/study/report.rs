//! `report.html`: the study as one self-contained page a person opens in a browser, next
//! to `tables.md`: the same Markdown (setup, case list, Tables 4-7 and the ISO/EN tables)
//! rendered with `pulldown-cmark`, followed by every figure of [`super::figures`] as
//! inline SVG (vector, searchable text, no image files and no network: the page holds
//! everything it shows; the PNG and CSV of each figure are in the study folder beside it).

use super::figures::Drawn;
use pulldown_cmark::{html, Options, Parser};
use std::fmt::Write as _;
use std::path::Path;

/// File name in the study folder.
pub const FILE: &str = "report.html";

const STYLE: &str = "body{font-family:Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:14px}\
th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}\
th:first-child,td:first-child{text-align:left}\
thead{background:#eee}\
figure{margin:2em 0}\
figure svg{display:block;max-width:100%;height:auto}\
figcaption{font-size:14px;color:#444;margin-top:.4em}\
code{background:#f3f3f3;padding:0 3px}";

/// HTML-escapes text content.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The page: `markdown` (the study's `tables.md`) and the figures.
pub fn page(markdown: &str, drawn: &[Drawn]) -> String {
    let mut body = String::with_capacity(markdown.len() * 2);
    html::push_html(&mut body, Parser::new_ext(markdown, Options::ENABLE_TABLES));
    let mut out = String::with_capacity(body.len() + drawn.len() * 200_000);
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    out.push_str("<title>railcosim study paper</title>\n");
    let _ = writeln!(out, "<style>{STYLE}</style>\n</head>\n<body>");
    out.push_str(&body);
    if !drawn.is_empty() {
        out.push_str("<h2>Figures</h2>\n");
    }
    for (k, d) in drawn.iter().enumerate() {
        let _ = writeln!(out, "<figure id=\"{}\">", escape(&d.stem));
        out.push_str(&d.figure.to_svg());
        let _ = writeln!(
            out,
            "<figcaption>Figure {}: {} (<code>{}.png</code>, <code>{}.csv</code>)</figcaption>\n</figure>",
            k + 1,
            escape(&d.caption),
            escape(&d.stem),
            escape(&d.stem)
        );
    }
    out.push_str("</body>\n</html>\n");
    out
}

/// Writes [`page`] into `dir` as [`FILE`].
pub fn write(dir: &Path, markdown: &str, drawn: &[Drawn]) -> anyhow::Result<()> {
    std::fs::write(dir.join(FILE), page(markdown, drawn))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_plot::{Chart, Figure, Series};

    #[test]
    fn tables_and_figures_are_in_the_page() {
        let md = "# Title\n\n| V | PSS |\n|---|---|\n| 120 | 0.1 |\n";
        let fig = Figure::new().panel(Chart::new("a < b").series(Series::line(
            "s",
            vec![0.0, 1.0],
            vec![1.0, 2.0],
        )));
        let page = page(
            md,
            &[Drawn {
                stem: "fig16-x".into(),
                caption: "caption & more".into(),
                figure: fig,
            }],
        );
        assert!(page.contains("<table>") && page.contains("<td>120</td>"));
        assert!(page.contains("<figure id=\"fig16-x\">\n<svg"));
        assert!(page.contains("caption &amp; more"));
        // Nothing is fetched: no src or href attribute anywhere.
        assert!(!page.contains(" src=") && !page.contains(" href="));
        assert_eq!(page.matches("<svg").count(), 1);
    }
}
