//! Drawing every figure of a 60 s recording at 1 kHz (the length of the thesis experiments) at
//! the default size (1600 x 1200): `plot_snap_in_60s`, `plot_path_switch_60s`,
//! `plot_teach_in_60s`, on the synthetic recordings of the tests. The recording is read from
//! disk each time, as `pathsnap plot` does. With `PATHSNAP_PLOT_OUT=dir` the figures are
//! written there (to look at them); else to a temporary directory.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Duration;

use common::{run, Kind};
use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use pathsnap_plot::{plot_run_report, PlotOptions};

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = std::env::var_os("PATHSNAP_PLOT_OUT").map_or_else(|| dir.path().to_path_buf(), Into::into);
    let mut group = c.benchmark_group("plot");
    // Flat sampling: 10 samples of one run each (a run takes ~0.4 s).
    group.sampling_mode(SamplingMode::Flat).sample_size(10);
    for (name, kind) in [
        ("plot_snap_in_60s", Kind::SnapIn),
        ("plot_path_switch_60s", Kind::PathSwitch),
        ("plot_teach_in_60s", Kind::TeachIn),
    ] {
        let mcap = dir.path().join(format!("{name}.mcap"));
        std::fs::write(&mcap, run(kind, 60.0, 1000.0, &[])).expect("write recording");
        let figures = out.join(name);
        group.bench_function(name, |b| {
            b.iter(|| plot_run_report(&mcap, &figures, &PlotOptions::default()).expect("plot"))
        });
    }
    group.finish();
}

criterion_group! {
    name = plot;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(6));
    targets = bench
}
criterion_main!(plot);
