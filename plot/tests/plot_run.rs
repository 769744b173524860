//! End-to-end tests of `plot_run` on synthetic recordings.

mod common;

use std::{collections::BTreeSet, fs::File, path::Path};

use common::{run, tcp_pos, Kind, X_END, X_START, Z0};
use pathsnap_plot::{
    plot_run, plot_run_report, plot_run_with, Figure, FigureLayout, PlotError, PlotOptions, PlotReport,
};

const DURATION: f64 = 6.0;
const RATE: f64 = 1000.0;

/// A small size keeps the tests fast.
fn options() -> PlotOptions {
    PlotOptions::default().size(960, 720)
}

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder = png::Decoder::new(File::open(path).expect("open png"));
        let mut reader = decoder.read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("png data");
        assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        Image {
            width: info.width,
            height: info.height,
            rgb: buf,
        }
    }

    fn px(&self, col: i64, row: i64) -> Option<[u8; 3]> {
        if col < 0 || row < 0 || col >= i64::from(self.width) || row >= i64::from(self.height) {
            return None;
        }
        let i = (row as usize * self.width as usize + col as usize) * 3;
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
}

/// A clearly coloured (not grey, not white) pixel.
fn coloured(p: [u8; 3]) -> bool {
    let (lo, hi) = (
        p.iter().min().copied().unwrap_or(0),
        p.iter().max().copied().unwrap_or(0),
    );
    hi - lo > 60
}

/// Something drawn: a coloured or a dark pixel (lines are coloured or black; the grid is light
/// grey).
fn ink(p: [u8; 3]) -> bool {
    coloured(p) || p.iter().all(|&c| c < 130)
}

/// The trajectory's colours: the blue (μ = 0, TTC) to red (μ = 1, PFC) map, with little green.
fn trajectory_colour(p: [u8; 3]) -> bool {
    p[1] < 80 && p[0].max(p[2]) > 120
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write recording");
    path
}

fn names(report: &PlotReport) -> BTreeSet<&'static str> {
    report.figures.iter().map(|f| f.figure.file_name()).collect()
}

/// Every written file is a PNG of the requested size with coloured pixels in each panel.
fn check_figures(report: &PlotReport, opts: &PlotOptions) {
    for fig in &report.figures {
        assert!(fig.path.is_file(), "{} missing", fig.path.display());
        let img = Image::read(&fig.path);
        assert_eq!(
            (img.width, img.height),
            (opts.width, opts.height),
            "{}",
            fig.path.display()
        );
        assert!(!fig.panels.is_empty() || fig.figure == Figure::Trajectory3d);
        // Text renders (from the embedded font): the title in the top rows and, in the time
        // series, the rotated y-axis labels at the left edge.
        let dark = |p: [u8; 3]| p.iter().all(|&c| c < 100);
        let count = |cols: std::ops::Range<i64>, rows: std::ops::Range<i64>| {
            rows.flat_map(|r| cols.clone().map(move |c| (c, r)))
                .filter(|&(c, r)| img.px(c, r).is_some_and(dark))
                .count()
        };
        let title = count(0..i64::from(img.width), 0..i64::from(img.height) / 30);
        assert!(
            title > 200,
            "{}: no title text ({title} dark pixels)",
            fig.path.display()
        );
        if fig.figure != Figure::Trajectory3d {
            let labels = count(0..i64::from(img.width) / 40, 0..i64::from(img.height));
            assert!(
                labels > 100,
                "{}: no y-axis labels ({labels} dark pixels)",
                fig.path.display()
            );
        }
        for panel in &fig.panels {
            // Inside the frame.
            let (l, r) = (panel.px_left as i64 + 3, panel.px_right as i64 - 3);
            let (t, b) = (panel.px_top as i64 + 3, panel.px_bottom as i64 - 3);
            assert!(
                l < r && t < b,
                "{}: panel {} has no area",
                fig.path.display(),
                panel.name
            );
            let mut n = 0;
            for row in t..=b {
                for col in l..=r {
                    if img.px(col, row).is_some_and(ink) {
                        n += 1;
                    }
                }
            }
            assert!(
                n >= 150,
                "{}: panel {:?} looks blank ({n} drawn pixels)",
                fig.path.display(),
                panel.name
            );
        }
    }
}

fn figure(report: &PlotReport, f: Figure) -> &FigureLayout {
    report
        .figures
        .iter()
        .find(|l| l.figure == f)
        .unwrap_or_else(|| panic!("{f} not written"))
}

#[test]
fn snap_in_run_writes_its_figures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = write(dir.path(), "snap_in.mcap", &run(Kind::SnapIn, DURATION, RATE, &[]));
    let out = dir.path().join("figures/snap_in");
    let opts = options();
    let report = plot_run_report(&mcap, &out, &opts).expect("plot");
    assert_eq!(report.mode.as_deref(), Some("snap_in"));
    assert_eq!(report.truncated, None);
    assert!(report.decode_errors.is_empty(), "{:?}", report.decode_errors);
    assert_eq!(
        names(&report),
        BTreeSet::from([
            "trajectory_3d.png",
            "weights.png",
            "drilling.png",
            "errors.png",
            "force_estimate.png"
        ])
    );
    let skipped: BTreeSet<Figure> = report.skipped.iter().map(|s| s.figure).collect();
    assert_eq!(skipped, BTreeSet::from([Figure::TeachIn, Figure::Beliefs]));
    check_figures(&report, &opts);
    // The Snap-In error figure has the thesis's five subplots (Figure 5.8).
    assert_eq!(figure(&report, Figure::Errors).panels.len(), 5);
    let traj = figure(&report, Figure::Trajectory3d);
    assert_eq!(
        traj.panels.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
        ["xy", "xz", "yz"]
    );
}

#[test]
fn xz_projection_of_a_constant_height_run_is_a_horizontal_line_at_that_height() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Without /wrenches: no force arrows drawn over the line.
    let mcap = write(
        dir.path(),
        "snap_in.mcap",
        &run(Kind::SnapIn, DURATION, RATE, &["/wrenches"]),
    );
    let opts = options().figures([Figure::Trajectory3d]);
    let report = plot_run_report(&mcap, dir.path(), &opts).expect("plot");
    let traj = figure(&report, Figure::Trajectory3d);
    let img = Image::read(&traj.path);
    let xz = traj.panel("xz").expect("xz panel");
    // Equal scale on both axes.
    let mx = (xz.px_right - xz.px_left) / (xz.x_range.1 - xz.x_range.0);
    let mz = (xz.px_bottom - xz.px_top) / (xz.y_range.1 - xz.y_range.0);
    assert!((mx - mz).abs() / mx < 0.01, "{mx} px/m vs {mz} px/m");

    let row0 = xz.to_pixel(X_START, Z0).1.round() as i64;
    let c0 = xz.to_pixel(X_START + 0.02, Z0).0.round() as i64;
    let c1 = xz.to_pixel(X_END - 0.02, Z0).0.round() as i64;
    assert!(c1 - c0 > 100, "the line should span many columns ({c0}..{c1})");
    let mut on_line = 0;
    for col in c0..=c1 {
        if (-2..=2).any(|d| img.px(col, row0 + d).is_some_and(trajectory_colour)) {
            on_line += 1;
        }
        // Nothing of the trajectory well above or below its row.
        for d in (6..60).flat_map(|d| [d, -d]) {
            assert!(
                !img.px(col, row0 + d).is_some_and(trajectory_colour),
                "trajectory pixel at column {col}, row {} ({d} px off the line at row {row0})",
                row0 + d
            );
        }
    }
    let n = c1 - c0 + 1;
    assert!(
        on_line * 100 >= n * 97,
        "only {on_line} of {n} columns show the line at row {row0}"
    );

    // The xy projection shows the sine in y: at a quarter of the run, y = +0.15 m.
    let xy = traj.panel("xy").expect("xy panel");
    let p = tcp_pos(0.25);
    let (col, row) = xy.to_pixel(p[0], p[1]);
    let (col, row) = (col.round() as i64, row.round() as i64);
    assert!(
        (-3..=3).any(|d| img.px(col, row + d).is_some_and(trajectory_colour)),
        "no trajectory at the top of the sine (column {col}, row {row})"
    );
}

#[test]
fn path_switch_run_writes_beliefs_and_errors_with_shaded_transitions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = write(dir.path(), "switch.mcap", &run(Kind::PathSwitch, DURATION, RATE, &[]));
    let opts = options();
    let report = plot_run_report(&mcap, dir.path(), &opts).expect("plot");
    assert_eq!(report.mode.as_deref(), Some("path_switch"));
    assert_eq!(
        names(&report),
        BTreeSet::from([
            "trajectory_3d.png",
            "drilling.png",
            "errors.png",
            "beliefs.png",
            "force_estimate.png"
        ])
    );
    check_figures(&report, &opts);
    // The transition (40%..55% of the run) is shaded grey in the beliefs figure.
    let beliefs = figure(&report, Figure::Beliefs);
    let img = Image::read(&beliefs.path);
    let panel = &beliefs.panels[0];
    let col = panel.to_pixel(0.47 * DURATION, 0.0).0.round() as i64;
    let (t, b) = (panel.px_top as i64 + 2, panel.px_bottom as i64 - 2);
    let grey = (t..=b).filter(|&r| img.px(col, r) == Some([215, 215, 215])).count() as i64;
    assert!(grey * 2 > b - t, "transition not shaded: {grey} of {} pixels", b - t);
    let col = panel.to_pixel(0.2 * DURATION, 0.0).0.round() as i64;
    let grey = (t..=b).filter(|&r| img.px(col, r) == Some([215, 215, 215])).count();
    assert_eq!(grey, 0, "shaded outside the transition");
    // The trajectory shows both controllers: PFC red and TTC blue.
    let traj = figure(&report, Figure::Trajectory3d);
    let img = Image::read(&traj.path);
    let xz = traj.panel("xz").expect("xz");
    let row = xz.to_pixel(0.0, Z0).1.round() as i64;
    let at = |s: f64| {
        let col = xz.to_pixel(tcp_pos(s)[0], Z0).0.round() as i64;
        (-2..=2)
            .filter_map(|d| img.px(col, row + d))
            .filter(|p| trajectory_colour(*p))
            .collect::<Vec<_>>()
    };
    assert!(at(0.2).iter().any(|p| p[0] > p[2]), "PFC part not red: {:?}", at(0.2));
    assert!(
        at(0.47).iter().any(|p| p[2] > p[0]),
        "TTC part not blue: {:?}",
        at(0.47)
    );
}

#[test]
fn teach_in_run_writes_the_teach_in_figure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = write(dir.path(), "teach.mcap", &run(Kind::TeachIn, DURATION, RATE, &[]));
    let opts = options();
    let report = plot_run_report(&mcap, dir.path(), &opts).expect("plot");
    assert_eq!(report.mode.as_deref(), Some("orientation_snap"));
    assert_eq!(
        names(&report),
        BTreeSet::from(["trajectory_3d.png", "teach_in.png", "force_estimate.png"])
    );
    check_figures(&report, &opts);
    assert_eq!(figure(&report, Figure::TeachIn).panels.len(), 4);
}

#[test]
fn truncated_recording_is_plotted_up_to_where_it_breaks() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bytes = run(Kind::SnapIn, DURATION, RATE, &[]);
    let cut = bytes.len() * 6 / 10;
    let mcap = write(dir.path(), "cut.mcap", &bytes[..cut]);
    let opts = options();
    let report = plot_run_report(&mcap, dir.path(), &opts).expect("a truncated file still plots");
    assert!(report.truncated.is_some(), "the truncation should be reported");
    assert!(report.messages > 1000);
    assert!(names(&report).contains("trajectory_3d.png"));
    assert!(names(&report).contains("weights.png"));
    check_figures(&report, &opts);
    // The time axis ends where the data ends (about 60% of the run, in whole chunks).
    let weights = figure(&report, Figure::Weights);
    let t_end = weights.panels[0].x_range.1;
    assert!(t_end > 0.3 * DURATION && t_end < 0.75 * DURATION, "t_end = {t_end}");
    // The trajectory stops there too: nothing at the row of Z0 beyond 85% of the x range.
    let traj = figure(&report, Figure::Trajectory3d);
    let img = Image::read(&traj.path);
    let xz = traj.panel("xz").expect("xz");
    let row = xz.to_pixel(0.0, Z0).1.round() as i64;
    let from = xz.to_pixel(tcp_pos(0.85)[0], Z0).0.round() as i64;
    let to = xz.to_pixel(X_END, Z0).0.round() as i64;
    for col in from..=to {
        assert!(!(-2..=2).any(|d| img.px(col, row + d).is_some_and(trajectory_colour)));
    }
}

#[test]
fn missing_channels_mean_fewer_figures_not_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let omit = [
        "/controller/state",
        "/controller/paths",
        "/controller/switch",
        "/wrenches",
        "/drill",
        "/robot/joints",
    ];
    let mcap = write(dir.path(), "tcp_only.mcap", &run(Kind::SnapIn, 2.0, 200.0, &omit));
    let written = plot_run_with(&mcap, dir.path(), &options()).expect("plot");
    assert_eq!(written, vec![dir.path().join("trajectory_3d.png")]);

    // A Path Switch run without /controller/switch: no beliefs, but the rest.
    let mcap = write(
        dir.path(),
        "no_switch.mcap",
        &run(Kind::PathSwitch, 2.0, 200.0, &["/controller/switch"]),
    );
    let out = dir.path().join("no_switch");
    let report = plot_run_report(&mcap, &out, &options()).expect("plot");
    assert!(!names(&report).contains("beliefs.png"));
    assert!(names(&report).contains("errors.png"));
    let reason = &report
        .skipped
        .iter()
        .find(|s| s.figure == Figure::Beliefs)
        .expect("beliefs skipped")
        .reason;
    assert!(reason.contains("/controller/switch"), "{reason}");
}

#[test]
fn selected_figures_only() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = write(dir.path(), "s.mcap", &run(Kind::SnapIn, 2.0, 200.0, &[]));
    let opts = options().figures([Figure::Errors, Figure::Beliefs]);
    let report = plot_run_report(&mcap, dir.path(), &opts).expect("plot");
    assert_eq!(names(&report), BTreeSet::from(["errors.png"]));
    assert_eq!(report.skipped.len(), 1);
    assert_eq!(Figure::from_name("errors"), Some(Figure::Errors));
    assert_eq!(Figure::from_name("trajectory_3d.png"), Some(Figure::Trajectory3d));
}

#[test]
fn default_options_write_1600_by_1200_and_create_the_directory() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = write(dir.path(), "s.mcap", &run(Kind::PathSwitch, 2.0, 500.0, &[]));
    let out = dir.path().join("a/b/c");
    let written = plot_run(&mcap, &out).expect("plot");
    assert_eq!(written.len(), 5);
    for path in &written {
        assert!(path.starts_with(&out));
        let img = Image::read(path);
        assert_eq!((img.width, img.height), (1600, 1200));
    }
}

#[test]
fn garbage_and_missing_files_are_clear_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let garbage = write(
        dir.path(),
        "garbage.mcap",
        b"this is not an MCAP file at all, just text\n",
    );
    let err = plot_run(&garbage, dir.path()).expect_err("garbage must fail");
    assert!(matches!(err, PlotError::NotMcap { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("garbage.mcap") && msg.contains("not an MCAP"), "{msg}");

    let missing = dir.path().join("nope.mcap");
    let err = plot_run(&missing, dir.path()).expect_err("missing file must fail");
    assert!(matches!(err, PlotError::Read { .. }), "{err:?}");
    assert!(err.to_string().contains("nope.mcap"), "{err}");

    // The MCAP magic and nothing readable after it.
    let header_only = write(dir.path(), "header_only.mcap", &run(Kind::SnapIn, 1.0, 10.0, &[])[..12]);
    let err = plot_run(&header_only, dir.path()).expect_err("no messages must fail");
    assert!(matches!(err, PlotError::NoMessages { .. }), "{err:?}");
    assert!(err.to_string().contains("header_only.mcap"), "{err}");

    // No figure was written for any of them.
    let pngs = std::fs::read_dir(dir.path())
        .expect("read dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png"))
        })
        .count();
    assert_eq!(pngs, 0);

    let err = plot_run_with(&garbage, dir.path(), &PlotOptions::default().size(10, 10)).expect_err("bad size");
    assert!(matches!(err, PlotError::InvalidOptions(_)), "{err:?}");
}
