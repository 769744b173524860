//! The command line under conditions users meet: a closed pipe, a runaway script, SIGTERM, a
//! full disk, mistakes `pathsnap check` must find before a run, and the help texts. Every
//! summary written here is validated against the published schema `docs/summary.schema.json`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_pathsnap")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn pathsnap(args: &[&str], cwd: &Path) -> Output {
    Command::new(exe())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run pathsnap")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn write(dir: &Path, name: &str, src: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, src).expect("write script");
    p
}

/// Reads a summary.json and validates it against `docs/summary.schema.json`.
fn summary(path: &Path) -> serde_json::Value {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("summary.json")).expect("summary is JSON");
    validate_summary(&s);
    s
}

fn validate_summary(s: &serde_json::Value) {
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo().join("docs/summary.schema.json")).expect("schema file"))
            .expect("schema is JSON");
    let v = jsonschema::validator_for(&schema).expect("schema compiles");
    let errors: Vec<String> = v
        .iter_errors(s)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "summary does not match docs/summary.schema.json: {errors:?}\n{s:#}"
    );
}

/// Messages in a finished MCAP file, read with the mcap crate (not pathsnap's reader): every
/// message decodes, and the last `/robot/joints` time.
fn mcap_messages(path: &Path) -> (usize, f64) {
    let bytes = std::fs::read(path).expect("read mcap");
    let mut n = 0;
    let mut t_last = 0.0;
    for m in mcap::MessageStream::new(&bytes).expect("mcap header") {
        let m = m.expect("every message of the recording decodes");
        n += 1;
        if m.channel.topic == "/robot/joints" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON message");
            t_last = v["t"].as_f64().expect("t");
        }
    }
    (n, t_last)
}

#[test]
fn a_closed_pipe_ends_output_quietly_without_a_panic() {
    let dir = tempfile::tempdir().expect("dir");
    let snap_in = repo().join("scenarios/regression/snap_in.rhai");
    let snap_in = snap_in.to_str().expect("utf8");
    let out_dir = dir.path().join("run");
    let out_dir = out_dir.to_str().expect("utf8");
    for args in [
        vec!["model", "--q", "0,0.5,0,-1,0,1,0"],
        vec!["model", "--q", "0,0.5,0,-1,0,1,0", "--json"],
        vec!["run", snap_in, "--out", out_dir, "--no-plots", "--events"],
        vec!["fmu", "--help"],
        vec!["urdf"],
    ] {
        // The reading end is closed before pathsnap starts: every write to stdout fails with
        // EPIPE, as after `| head -1` has read its line.
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader);
        let o = Command::new(exe())
            .args(&args)
            .current_dir(dir.path())
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .expect("run pathsnap");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe") && !err.contains("backtrace"),
            "{args:?}: {err}"
        );
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
    }
    // The run did its work regardless: the summary is complete.
    let s = summary(&dir.path().join("run/summary.json"));
    assert_eq!(s["outcome"], "ok");
    assert!(s["sim_time_s"].as_f64().expect("t") > 5.0);
}

#[test]
fn a_runaway_loop_ends_at_the_wall_time_limit_with_exit_2_and_complete_files() {
    let dir = tempfile::tempdir().expect("dir");
    let script = write(dir.path(), "loop.rhai", "loop {\n    run(0.001);\n}\n");
    let started = Instant::now();
    let o = pathsnap(
        &[
            "run",
            script.to_str().expect("utf8"),
            "--out",
            "out",
            "--no-plots",
            "--max-wall-time",
            "1.5",
        ],
        dir.path(),
    );
    let wall = started.elapsed().as_secs_f64();
    let (out, err) = text(&o);
    println!("{out}{err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    // The message names the limit, the option and where the script looped.
    assert!(err.contains("loop.rhai:2:5"), "{err}");
    assert!(err.contains("wall-time limit of 1.5 s (--max-wall-time)"), "{err}");
    // Stopped within a few checks of the limit (64 steps at a time), not at the simulated-time limit.
    assert!(wall < 15.0, "took {wall} s");
    let s = summary(&dir.path().join("out/summary.json"));
    assert_eq!(s["outcome"], "error");
    assert!(s["error"].as_str().expect("error").contains("--max-wall-time"));
    let t = s["sim_time_s"].as_f64().expect("t");
    assert!(t > 0.05 && t < 3600.0, "{t}");
    // The recording was finished properly: readable to the end, up to the last step.
    let (n, t_last) = mcap_messages(&dir.path().join("out/run.mcap"));
    assert_eq!(Some(n as u64), s["mcap_messages"].as_u64());
    assert!((t_last - t).abs() < 0.0015, "recording ends at {t_last}, run at {t}");
}

#[test]
fn the_simulated_time_and_recording_size_limits_end_a_run_with_exit_2() {
    let dir = tempfile::tempdir().expect("dir");
    let script = write(dir.path(), "loop.rhai", "loop { run(0.001); }\n");
    let script = script.to_str().expect("utf8");
    let o = pathsnap(
        &["run", script, "--out", "a", "--no-plots", "--max-sim-time", "0.75"],
        dir.path(),
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("simulated-time limit of 0.75 s (--max-sim-time)"), "{err}");
    let s = summary(&dir.path().join("a/summary.json"));
    assert!((s["sim_time_s"].as_f64().expect("t") - 0.75).abs() < 1.5e-3, "{s}");

    let o = pathsnap(
        &["run", script, "--out", "b", "--no-plots", "--max-recording-mb", "0.3"],
        dir.path(),
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("reached the size limit of 0.3 MB (--max-recording-mb)"),
        "{err}"
    );
    assert!(err.contains("--record-every"), "{err}");
    let bytes = std::fs::metadata(dir.path().join("b/run.mcap")).expect("mcap").len();
    // Checked every 64 steps; the writer thread's last chunk comes on top.
    assert!((300_000..2_000_000).contains(&bytes), "{bytes} bytes");
    let s = summary(&dir.path().join("b/summary.json"));
    assert_eq!(s["outcome"], "error");
    mcap_messages(&dir.path().join("b/run.mcap"));
}

#[test]
fn sigterm_stops_a_run_like_ctrl_c_with_a_complete_summary_and_exit_130() {
    let dir = tempfile::tempdir().expect("dir");
    let script = write(dir.path(), "long.rhai", "run(600.0);\n");
    let child = Command::new(exe())
        .args(["run", script.to_str().expect("utf8"), "--out", "out", "--no-plots"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait until the recording has started, then send SIGTERM.
    let mcap = dir.path().join("out/run.mcap");
    let t0 = Instant::now();
    while std::fs::metadata(&mcap).map_or(0, |m| m.len()) < 100_000 {
        assert!(t0.elapsed() < Duration::from_secs(60), "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
    let o = child.wait_with_output().expect("wait");
    let (out, err) = text(&o);
    println!("{out}{err}");
    assert_eq!(o.status.code(), Some(130), "{err}");
    let s = summary(&dir.path().join("out/summary.json"));
    assert_eq!(s["outcome"], "interrupted");
    let t = s["sim_time_s"].as_f64().expect("t");
    assert!(t > 0.0 && t < 600.0, "{t}");
    let (n, t_last) = mcap_messages(&mcap);
    assert_eq!(Some(n as u64), s["mcap_messages"].as_u64());
    assert!((t_last - t).abs() < 0.0015, "recording ends at {t_last}, run at {t}");
}

#[test]
fn a_summary_that_cannot_be_written_is_printed_instead_and_named() {
    let dir = tempfile::tempdir().expect("dir");
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).expect("mkdir");
    // /dev/full: every write fails with ENOSPC, as on a full disk.
    std::os::unix::fs::symlink("/dev/full", out.join("summary.json")).expect("symlink");
    let script = repo().join("scenarios/regression/snap_in.rhai");
    let o = pathsnap(
        &["run", script.to_str().expect("utf8"), "--out", "out", "--no-plots"],
        dir.path(),
    );
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("out/summary.json") && err.contains("No space left on device") && err.contains("on stdout"),
        "{err}"
    );
    // Nothing is lost: the summary is on stdout, complete.
    let json = &stdout[stdout.find("\n{").expect("summary JSON on stdout") + 1..];
    let s: serde_json::Value = serde_json::from_str(json).expect("JSON");
    validate_summary(&s);
    assert_eq!(s["outcome"], "ok");
    assert_eq!(s["expectations"]["passed"], 7);
}

#[test]
fn a_recording_cut_by_the_file_system_names_the_file_the_cause_and_what_is_kept() {
    let dir = tempfile::tempdir().expect("dir");
    let script = repo().join("scenarios/regression/snap_in.rhai");
    // A 1 MB file-size limit (ulimit -f, 512-byte blocks) cuts the MCAP part way through the
    // run; SIGXFSZ ignored, so the write fails with EFBIG as a full disk fails with ENOSPC.
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 2000; exec '{}' run '{}' --out out --no-plots",
            exe(),
            script.display()
        ))
        .current_dir(dir.path())
        .output()
        .expect("bash");
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("out/run.mcap"), "{err}");
    assert!(err.contains("File too large"), "the operating system's reason: {err}");
    assert!(
        err.contains("the recording failed at t = ") && err.contains("summary.json covers"),
        "{err}"
    );
    let s = summary(&dir.path().join("out/summary.json"));
    assert_eq!(s["outcome"], "error");
    assert!(
        s["mcap_messages"].is_null(),
        "the message count of a cut recording is unknown"
    );
    assert!(s["sim_time_s"].as_f64().expect("t") > 0.1);
}

#[test]
fn check_finds_wrong_literals_argument_counts_and_names_before_a_run() {
    let dir = tempfile::tempdir().expect("dir");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "mode(\"snapin\");\n",
            "x.rhai:1:1",
            &["unknown mode \"snapin\"", "snap_in"],
        ),
        (
            "mode(\"snap_in\", \"fast\");\n",
            "x.rhai:1:1",
            &["invalid preset", "path_switch"],
        ),
        (
            "run(0.1);\nrun(\"ten\");\n",
            "x.rhai:2:1",
            &["run seconds must be a number", "\"ten\""],
        ),
        (
            "run(-1);\n",
            "x.rhai:1:1",
            &["run seconds = -1 s is out of range (0 ..= 3600 s)"],
        ),
        (
            "run(1.0, 2.0);\n",
            "x.rhai:1:1",
            &["run: called with 2 arguments, takes 1 argument"],
        ),
        (
            "grab(1);\n",
            "x.rhai:1:1",
            &["grab: called with 1 argument, takes 0 arguments"],
        ),
        (
            "fn twice(a) { run(a); run(a); }\ntwice(1, 2);\n",
            "x.rhai:2:1",
            &["twice: called with 2 arguments, takes 1 argument"],
        ),
        (
            "start_before_hole(4);\n",
            "x.rhai:1:1",
            &["hole 4 out of range (1 ..= 3)"],
        ),
        (
            "plant_inertia(\"cad\");\n",
            "x.rhai:1:1",
            &["lbrstack_cad", "drake_menagerie"],
        ),
        (
            "move_by([0.0, 0.1], 1.0);\n",
            "x.rhai:1:1",
            &["move_by delta must have 3 entries, got 2"],
        ),
        (
            "hold_position(\"yes\");\n",
            "x.rhai:1:1",
            &["hold_position must be true or false"],
        ),
    ];
    for (src, at, needles) in cases {
        write(dir.path(), "x.rhai", src);
        let o = pathsnap(&["check", "x.rhai"], dir.path());
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{src}: {err}");
        assert!(err.contains(at), "{src}: expected {at} in {err}");
        for n in *needles {
            assert!(err.contains(n), "{src}: expected {n:?} in {err}");
        }
    }
    // Computed arguments, closures and the standard library are left alone.
    write(
        dir.path(),
        "ok.rhai",
        "let x = [1.0, 2.0];\nx.push(3.0);\nlet s = \"snap_in\";\nmode(s);\nrun(x.len() * 0.01);\n\
         mode(\"path_following\", 0);\nwait_until(|| time() > 0.05, 1.0);\n",
    );
    let o = pathsnap(&["check", "ok.rhai"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o).1);
    // Every bundled scenario passes.
    for entry in std::fs::read_dir(repo().join("scenarios/regression")).expect("dir") {
        let p = entry.expect("entry").path();
        if p.extension().is_some_and(|e| e == "rhai") {
            let o = pathsnap(&["check", p.to_str().expect("utf8")], dir.path());
            assert_eq!(o.status.code(), Some(0), "{}: {}", p.display(), text(&o).1);
        }
    }
}

#[test]
fn check_validates_set_values_of_script_variables_and_names_settings_errors() {
    let dir = tempfile::tempdir().expect("dir");
    write(
        dir.path(),
        "v.rhai",
        "let force = variable(\"force\", 35.0);\nlet n = variable(\"holes\", 3);\nlet on = variable(\"spin\", true);\nrun(0.01);\n",
    );
    let cases: &[(&str, &[&str])] = &[
        ("force=abc", &["v.rhai:1:13", "--set force=abc: expected a number"]),
        ("holes=2.5", &["v.rhai:2:9", "--set holes=2.5: expected an integer"]),
        ("spin=3", &["v.rhai:3:10", "--set spin=3: expected true or false"]),
        (
            "plant_inertia=foo",
            &[
                "--set plant_inertia=foo",
                "unknown value \"foo\"",
                "lbrstack_cad, drake_menagerie",
            ],
        ),
        (
            "seed=-1",
            &["--set seed=-1", "-1 is not allowed", "an integer in 0 ..="],
        ),
        (
            "snap.combination=avg",
            &["--set snap.combination=avg", "min", "max", "product"],
        ),
        ("operator.hand.stiffness=-5", &["invalid operator.hand.stiffness: -5"]),
    ];
    for (set, needles) in cases {
        let o = pathsnap(&["check", "v.rhai", "--set", set], dir.path());
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        for n in *needles {
            assert!(err.contains(n), "--set {set}: expected {n:?} in {err}");
        }
        assert!(!err.contains("plant:"), "--set {set}: {err}");
        assert!(!err.contains('`'), "raw serde text in {err}");
    }
    let o = pathsnap(
        &[
            "check",
            "v.rhai",
            "--set",
            "force=50",
            "--set",
            "holes=2",
            "--set",
            "spin=false",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o).1);
}

#[test]
fn help_texts_name_every_fmu_and_every_exit_code() {
    let dir = tempfile::tempdir().expect("dir");
    let (out, _) = text(&pathsnap(&["fmu", "--help"], dir.path()));
    for f in ["pathsnap_plant.fmu", "pathsnap_controller.fmu", "pathsnap_cell.fmu"] {
        assert!(out.contains(f), "fmu --help lacks {f}: {out}");
    }
    let (out, _) = text(&pathsnap(&["run", "--help"], dir.path()));
    for needle in [
        "Exit codes",
        "  0 ",
        "  1 ",
        "  2 ",
        "  130 ",
        "SIGTERM",
        "--max-sim-time",
        "--max-wall-time",
        "--max-recording-mb",
    ] {
        assert!(out.contains(needle), "run --help lacks {needle:?}: {out}");
    }
    let (out, _) = text(&pathsnap(&["--help"], dir.path()));
    assert!(out.contains("pathsnap_cell.fmu") && out.contains("130"), "{out}");
}
