//! `pathsnap run --plots svg` and `pathsnap plot --format svg|png`.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output};

fn pathsnap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathsnap"))
        .args(args)
        .output()
        .expect("run pathsnap")
}

fn files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn run_and_plot_write_svg_figures_and_refuse_unknown_formats() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = dir.path().join("short.rhai");
    std::fs::write(
        &script,
        "mode(\"path_switch\", \"path_switch\");\nstart_joints_deg([-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, 5.5]);\nrun(0.5);\n",
    )
    .expect("write script");
    let out = dir.path().join("out");
    let o = pathsnap(&[
        "run",
        script.to_str().expect("path"),
        "--out",
        out.to_str().expect("path"),
        "--plots",
        "svg",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = files(&out.join("plots"));
    assert!(!svg.is_empty());
    for name in &svg {
        assert!(name.ends_with(".svg"), "{name}");
        let text = std::fs::read_to_string(out.join("plots").join(name)).expect("read");
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{name}"
        );
    }
    // The same figures as PNG from the recording.
    let png_dir = dir.path().join("png");
    let o = pathsnap(&[
        "plot",
        out.join("run.mcap").to_str().expect("path"),
        "--out",
        png_dir.to_str().expect("path"),
        "--format",
        "png",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png: BTreeSet<String> = files(&png_dir).into_iter().map(|n| n.replace(".png", ".svg")).collect();
    assert_eq!(png, svg);

    let o = pathsnap(&["plot", out.join("run.mcap").to_str().expect("path"), "--format", "pdf"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("pdf") && err.contains("png, svg"), "{err}");
}
