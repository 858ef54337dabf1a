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

/// Decoded RGBA8 pixels of a PNG, with its size.
fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(bytes).read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgba, "resvg writes RGBA");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The PNG has the SVG's size at two pixels per unit and is a picture, not a blank
/// canvas: at least 3 % of its pixels are neither the background nor white, and the
/// curves bring many distinct colours.
fn assert_png_of_svg(dir: &std::path::Path, stem: &str) {
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
    let (w, h) = svg_size(&svg);
    let (pw, ph, px) = decode(&std::fs::read(dir.join(format!("{stem}.png"))).unwrap());
    assert_eq!((pw, ph), (2 * w, 2 * h), "{stem}");
    let pixels: Vec<&[u8]> = px.chunks_exact(4).collect();
    let background = [0xfa, 0xfa, 0xfa, 0xff];
    let inked = pixels
        .iter()
        .filter(|p| **p != background && **p != [0xff; 4])
        .count();
    assert!(
        inked * 100 > 3 * pixels.len(),
        "{stem}: only {inked} of {} pixels drawn",
        pixels.len()
    );
    let colours: std::collections::BTreeSet<&[u8]> = pixels.iter().copied().collect();
    assert!(colours.len() > 50, "{stem}: {} colours", colours.len());
}

/// Fields of one CSV line (quoted fields with doubled quotes).
fn fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// The `(x, y)` rows of `series` in `panel` of a figure's CSV (`panel,series,...,x,y`).
fn csv_series(dir: &std::path::Path, stem: &str, panel: &str, series: &str) -> Vec<(f64, f64)> {
    let csv = std::fs::read_to_string(dir.join(format!("{stem}.csv"))).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("panel,series,x_label,y_label,x,y"));
    lines
        .map(fields)
        .filter(|f| f[0] == panel && f[1] == series)
        .map(|f| (f[4].parse().unwrap(), f[5].parse().unwrap()))
        .collect()
}

#[test]
fn identify_damper_plot_writes_figs_7_to_9_from_the_checking_data() {
    let out = scratch("fig7-9").join("figures");
    let o = railcosim(&[
        "anfis",
        "identify-damper",
        "--epochs",
        "2",
        "--rail-only",
        "--json",
        "--plot",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let stems = [
        "fig07-piston-velocity",
        "fig08-inverse-current",
        "fig09-forward-force",
    ];
    for stem in stems {
        assert_png_of_svg(&out, stem);
    }
    // Fig. 7 draws the checking samples (odd indices) of the record the identification
    // ran on: the same damper and seeded excitation simulated here.
    let mut opts = railcosim_identify::IdentifyOptions::default();
    opts.damper.scale = railcosim_damper::DEFAULT_SCALE;
    let rec = railcosim_identify::simulate(&opts.damper, &opts.excitation).unwrap();
    let v = csv_series(
        &out,
        stems[0],
        "Piston velocity of the excitation (checking samples)",
        "ẋ",
    );
    assert_eq!(
        v.len(),
        (0..rec.len())
            .filter(|&i| i % 2 == 1 && rec.t[i] < 2.0)
            .count()
    );
    for (k, (t, xd)) in v.iter().take(50).enumerate() {
        assert_eq!((*t, *xd), (rec.t[2 * k + 1], rec.xd[2 * k + 1]), "row {k}");
    }
    // Fig. 8: the target is the command of the record in amperes; the prediction tracks
    // it to within a few times the reported checking RMSE.
    let i_max = opts.damper.command_map.i_max;
    let panel = "Command current: target and predicted";
    let target = csv_series(&out, stems[1], panel, "target");
    let predicted = csv_series(&out, stems[1], panel, "ANFIS");
    assert_eq!(target.len(), v.len());
    for (k, (_, i)) in target.iter().take(50).enumerate() {
        assert!((i - rec.c[2 * k + 1] * i_max).abs() < 1e-12, "row {k}");
    }
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rmse = report[0]["inverse_rmse_chk_amps"].as_f64().unwrap();
    let err = (target
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a.1 - b.1).powi(2))
        .sum::<f64>()
        / target.len() as f64)
        .sqrt();
    assert!(
        err > 0.0 && err < 3.0 * rmse,
        "plotted {err} A vs reported {rmse} A"
    );
    // Fig. 9: target force in kN.
    let f = csv_series(
        &out,
        stems[2],
        "Damper force: target and predicted",
        "target",
    );
    assert!((f[0].1 - 1e-3 * rec.f[1]).abs() < 1e-12);
}

#[test]
fn compare_controllers_plot_draws_fig_12_with_table_3_in_the_legend() {
    let out = scratch("fig12").join("figures");
    let o = railcosim(&[
        "compare-controllers",
        "--json",
        "--plot",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_png_of_svg(&out, "fig12-controllers");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    for r in rows {
        let m = &r["metrics"];
        let name = format!(
            "{}: OS {:.1} %, ts {:.2} s",
            r["controller"].as_str().unwrap(),
            m["overshoot_pct"].as_f64().unwrap(),
            m["settling_s"].as_f64().unwrap()
        );
        let case = r["case"].as_str().unwrap();
        let panel = format!("{case} case (OS: overshoot, ts: settling time from the onset at 5 s)");
        let pts = csv_series(&out, "fig12-controllers", &panel, &name);
        assert!(pts.len() > 1000, "{panel} / {name}: {} points", pts.len());
        // From 1 s before the onset, every 5 ms, at rest before the event.
        assert!((pts[0].0 - 4.0).abs() < 1e-9 && (pts[1].0 - pts[0].0 - 0.005).abs() < 1e-9);
        assert!(pts[0].1.abs() < 1e-6, "{name}: {:?}", pts[0]);
        // The drawn first peak is the table's p1.
        let p1 = m["p1"].as_f64().unwrap();
        let peak = pts.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        assert!(peak >= 0.95 * p1.abs(), "{name}: peak {peak} vs p1 {p1}");
    }
}

#[test]
fn study_paper_draws_figs_16_17_and_the_index_panels() {
    let out = scratch("fig16-17").join("study");
    let o = railcosim(&[
        "study",
        "paper",
        "--in-process",
        "--quiet",
        "--track",
        "eq19",
        "--speeds",
        "120",
        "--duration",
        "8",
        "--settle",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for stem in ["study-eq19", "fig16-eq19-120kmh", "fig17-eq19-120kmh"] {
        assert_png_of_svg(&out, stem);
    }
    // Fig. 16 holds each strategy's thinned history exactly as its recorder wrote it.
    for case in ["PSS", "Sa-L", "Sa-H", "Sa-C"] {
        let run = out.join("eq19/120kmh").join(case);
        let drawn = csv_series(&out, "fig16-eq19-120kmh", case, case);
        let recorded = csv_series(&run, "acceleration", "Vertical acceleration", "cg");
        assert!(recorded.len() > 1000);
        assert_eq!(drawn, recorded, "{case}");
        let psd = csv_series(
            &out,
            "fig17-eq19-120kmh",
            "Welch PSD after settling, cg",
            case,
        );
        let rec_psd = csv_series(
            &run,
            "psd",
            "Vertical acceleration PSD (after settling)",
            "cg",
        );
        assert_eq!(psd, rec_psd, "{case}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<figure").count(), 3);
    assert!(html.contains("<table>"));
}
