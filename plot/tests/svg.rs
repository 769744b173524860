//! SVG figures: well-formed XML with the PNG's layout, and the plotted series in it.

mod common;

use std::collections::BTreeSet;

use common::{run, Kind, X_END, X_START, Z0};
use pathsnap_plot::{plot_run_report, Figure, Format, PlotOptions};

fn options() -> PlotOptions {
    PlotOptions::default().size(960, 720)
}

/// `#rrggbb` -> [r, g, b].
fn hex_colour(s: &str) -> Option<[u8; 3]> {
    let h = s.strip_prefix('#')?;
    if h.len() != 6 {
        return None;
    }
    let c = |i: usize| u8::from_str_radix(&h[i..i + 2], 16).ok();
    Some([c(0)?, c(2)?, c(4)?])
}

/// The points of a `points="x,y x,y ..."` attribute.
fn points(s: &str) -> Vec<(f64, f64)> {
    s.split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// The trajectory's colours: the blue (μ = 0) to red (μ = 1) map, with little green.
fn trajectory_colour(p: [u8; 3]) -> bool {
    p[1] < 80 && p[0].max(p[2]) > 120
}

#[test]
fn svg_figures_are_well_formed_with_the_png_layout_and_hold_the_plotted_series() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = dir.path().join("snap_in.mcap");
    // Without /wrenches: no force arrows drawn over the trajectory.
    std::fs::write(&mcap, run(Kind::SnapIn, 6.0, 1000.0, &["/wrenches"])).expect("write");
    let png = plot_run_report(&mcap, &dir.path().join("png"), &options()).expect("png");
    let svg = plot_run_report(&mcap, &dir.path().join("svg"), &options().format(Format::Svg)).expect("svg");

    let names: BTreeSet<String> = svg
        .figures
        .iter()
        .map(|f| f.path.file_name().expect("name").to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        BTreeSet::from(["trajectory_3d.svg", "weights.svg", "drilling.svg", "errors.svg"].map(String::from))
    );
    // The same figures with the same panels at the same pixels as the PNGs.
    assert_eq!(png.figures.len(), svg.figures.len());
    for (p, s) in png.figures.iter().zip(&svg.figures) {
        assert_eq!(p.figure, s.figure);
        assert_eq!(p.panels, s.panels, "{}", s.figure);
    }

    for fig in &svg.figures {
        let text = std::fs::read_to_string(&fig.path).expect("read svg");
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", fig.path.display()));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(root.attribute("width"), Some("960"));
        assert_eq!(root.attribute("height"), Some("720"));
        let polylines = root.descendants().filter(|n| n.has_tag_name("polyline")).count();
        assert!(polylines > 0, "{}: no polyline", fig.path.display());
        // Text is text (searchable, scalable), not pixels.
        assert!(
            root.descendants().any(|n| n.has_tag_name("text")),
            "{}: no text element",
            fig.path.display()
        );
    }

    // The trajectory: at constant height Z0 it is a horizontal line in the xz projection, from
    // X_START to X_END. Every trajectory-coloured polyline vertex inside the xz panel lies on
    // that row, and together they span the columns of the run.
    let traj = svg
        .figures
        .iter()
        .find(|f| f.figure == Figure::Trajectory3d)
        .expect("trajectory");
    let xz = traj.panel("xz").expect("xz panel");
    let text = std::fs::read_to_string(&traj.path).expect("read");
    let doc = roxmltree::Document::parse(&text).expect("parse");
    let row0 = xz.to_pixel(X_START, Z0).1;
    let (c0, c1) = (xz.to_pixel(X_START, Z0).0, xz.to_pixel(X_END, Z0).0);
    let mut cols = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("polyline")) {
        let Some(colour) = n.attribute("stroke").and_then(hex_colour) else {
            continue;
        };
        if !trajectory_colour(colour) {
            continue;
        }
        for (x, y) in points(n.attribute("points").unwrap_or("")) {
            if xz.contains_pixel(x, y) {
                assert!(
                    (y - row0).abs() <= 1.0,
                    "vertex ({x}, {y}) is off the line at row {row0}"
                );
                cols.push(x);
            }
        }
    }
    cols.sort_by(f64::total_cmp);
    assert!(
        cols.len() > 50,
        "only {} trajectory vertices in the xz panel",
        cols.len()
    );
    let (first, last) = (cols[0], cols[cols.len() - 1]);
    assert!(
        (first - c0).abs() <= 2.0 && (last - c1).abs() <= 2.0,
        "{first}..{last} vs {c0}..{c1}"
    );
    let gap = cols.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap <= 10.0, "a gap of {gap} px in the line");
}

#[test]
fn figure_names_and_formats() {
    assert_eq!(Figure::Errors.file_name_in(Format::Svg), "errors.svg");
    assert_eq!(Figure::Errors.file_name_in(Format::Png), Figure::Errors.file_name());
    assert_eq!(Figure::from_name("beliefs.svg"), Some(Figure::Beliefs));
    assert_eq!("SVG".parse::<Format>(), Ok(Format::Svg));
    let e = "pdf".parse::<Format>().expect_err("pdf");
    assert!(e.to_string().contains("png, svg"), "{e}");
}
