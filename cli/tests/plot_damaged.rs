//! `pathsnap plot` on damaged copies of a recording: a truncated copy (`head -c`) and one with
//! 200 flipped bytes. It draws what is valid, says where and why the data ends, exits 1; the
//! intact file plots with exit 0.

use std::path::Path;
use std::process::Command;

fn pathsnap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pathsnap"))
        .args(args)
        .output()
        .expect("run pathsnap")
}

fn plot(mcap: &Path, out: &Path) -> (Option<i32>, String, usize) {
    let o = pathsnap(&[
        "plot",
        mcap.to_str().expect("path"),
        "--out",
        out.to_str().expect("path"),
    ]);
    let figures = std::fs::read_dir(out).map_or(0, |d| d.count());
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        figures,
    )
}

#[test]
fn damaged_recordings_are_plotted_from_what_is_valid_and_exit_1() {
    let dir = tempfile::tempdir().expect("dir");
    let run = dir.path().join("run");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/regression/switch.rhai");
    let o = pathsnap(&["run", scenario, "--out", run.to_str().expect("path"), "--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(run.join("run.mcap")).expect("mcap");
    assert!(bytes.len() > 6_000_000, "{} bytes", bytes.len());

    let (code, err, n) = plot(&run.join("run.mcap"), &dir.path().join("intact"));
    assert_eq!(code, Some(0), "{err}");
    assert!(n >= 4);

    // Cut at 5,000,000 bytes: no summary; read up to the last complete chunk.
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..5_000_000]).expect("write");
    let (code, err, n) = plot(&cut, &dir.path().join("cut"));
    println!("{err}");
    assert_eq!(code, Some(1));
    assert!(err.contains("truncated at 5,000,000 bytes, t = "), "{err}");
    assert!(err.contains("the end of the run is missing"), "{err}");
    assert!(n >= 4, "{n} figures from the truncated copy");

    // 200 flipped bytes in the middle of the data: those chunks are skipped, the rest read.
    let mut bad = bytes.clone();
    let mid = bytes.len() / 2;
    for b in &mut bad[mid..mid + 200] {
        *b ^= 0xA5;
    }
    let corrupt = dir.path().join("corrupt.mcap");
    std::fs::write(&corrupt, &bad).expect("write");
    let (code, err, n) = plot(&corrupt, &dir.path().join("corrupt"));
    println!("{err}");
    assert_eq!(code, Some(1));
    assert!(
        err.contains("damaged: ") && err.contains("chunks unreadable, the first at byte "),
        "{err}"
    );
    // The chunks after the damage are read: the data goes on to the end of the run.
    let end = err.split("read the rest up to t = ").nth(1).expect("end time");
    let (read, total) = end.split_once(" s of ").expect("of total");
    let total: f64 = total.split(' ').next().expect("total").parse().expect("number");
    assert!((read.parse::<f64>().expect("number") - total).abs() < 0.15, "{err}");
    assert!(n >= 4);
}
