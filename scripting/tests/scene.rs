//! The 3D scene of a recording (`path_switch_drilling.rhai`): the robot's geometry is in the
//! file (URDF attachment and `foxglove.SceneUpdate` primitives locked to the link frames), the
//! static scene (paths, panels, robot) is in every 1 s window, and `/tf` is the URDF's frame
//! tree whose composition reproduces the recorded TCP pose.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::OnceLock;

use common::*;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pathsnap_models::urdf::{frames, iiwa14_urdf, iiwa14_visuals};
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_scripting::{RunOptions, Scenario};
use serde_json::Value;

struct Recorded {
    _dir: tempfile::TempDir,
    mcap: PathBuf,
    sim_time_s: f64,
}

/// The Path Switch drilling run, recorded once for all tests of this file.
fn recorded() -> &'static Recorded {
    static REC: OnceLock<Recorded> = OnceLock::new();
    REC.get_or_init(|| {
        let dir = tempfile::tempdir().expect("dir");
        let r = Scenario::load(&scenario("scenarios/path_switch_drilling.rhai"))
            .expect("compiles")
            .run(RunOptions {
                out_dir: Some(dir.path().to_path_buf()),
                ..RunOptions::default()
            })
            .expect("runs");
        assert_eq!(r.exit_code(), 0);
        Recorded {
            mcap: dir.path().join("run.mcap"),
            sim_time_s: r.summary.sim_time_s,
            _dir: dir,
        }
    })
}

/// `(log time [s], JSON)` of every message on `topic`.
fn messages(topic: &str) -> Vec<(f64, Value)> {
    let data = std::fs::read(&recorded().mcap).expect("mcap");
    mcap::MessageStream::new(&data)
        .expect("header")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            assert_eq!(m.channel.message_encoding, "json");
            (m.log_time as f64 * 1e-9, serde_json::from_slice(&m.data).expect("json"))
        })
        .collect()
}

#[test]
fn the_static_scene_is_in_every_one_second_window() {
    let rec = recorded();
    let statics = messages("/scene/static");
    let times: Vec<f64> = statics.iter().map(|(t, _)| *t).collect();
    println!(
        "{} static scene messages over {:.1} s: {:?} ...",
        times.len(),
        rec.sim_time_s,
        &times[..4]
    );
    assert!(rec.sim_time_s > 60.0);
    // Every window [a, a + 1 s) inside the recording holds a static scene message, for
    // windows starting anywhere (checked at 10 ms offsets).
    let mut a = 0.0;
    while a + 1.0 <= rec.sim_time_s {
        assert!(
            times.iter().any(|&t| t >= a - 1e-9 && t < a + 1.0),
            "no static scene in [{a:.2}, {:.2}) s",
            a + 1.0
        );
        a += 0.01;
    }
    // Each is complete: the three paths, the three panels and every robot link.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let want_robot: BTreeSet<String> = iiwa14_visuals(&model)
        .iter()
        .map(|v| format!("robot/{}", v.frame))
        .collect();
    assert_eq!(want_robot.len(), 9, "base, 7 links, the drill");
    for (t, m) in &statics {
        let ids: BTreeSet<String> = m["entities"]
            .as_array()
            .expect("entities")
            .iter()
            .map(|e| e["id"].as_str().expect("id").to_string())
            .collect();
        for id in [
            "path/hole1",
            "path/hole2",
            "path/hole3",
            "panel/1",
            "panel/2",
            "panel/3",
        ] {
            assert!(ids.contains(id), "{id} missing at t = {t}");
        }
        assert!(want_robot.is_subset(&ids), "robot geometry missing at t = {t}");
    }
    // The force arrows are on their own topic, so a seek (which restores the last message per
    // topic) cannot drop the static scene.
    assert!(messages("/scene").iter().all(|(_, m)| m["entities"]
        .as_array()
        .expect("entities")
        .iter()
        .all(|e| e["id"].as_str().is_some_and(|id| id.starts_with("force/")))));
}

#[test]
fn robot_entities_are_locked_to_the_urdf_link_frames_and_sized_like_its_visuals() {
    let statics = messages("/scene/static");
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let (_, m) = &statics[0];
    for v in iiwa14_visuals(&model) {
        let e = m["entities"]
            .as_array()
            .expect("entities")
            .iter()
            .find(|e| e["id"] == format!("robot/{}", v.frame))
            .expect("entity");
        assert_eq!(e["frame_id"], v.frame);
        assert_eq!(e["frame_locked"], true);
        let n = ["cubes", "cylinders", "spheres"]
            .iter()
            .map(|k| e[*k].as_array().map_or(0, Vec::len))
            .sum::<usize>();
        assert_eq!(n, v.shapes.len(), "{}", v.frame);
    }
    // The drill bit: its tip (cylinder centre + half its length along its axis) is the TCP,
    // 130 mm in front of the flange (to f32 precision).
    let drill = m["entities"]
        .as_array()
        .expect("entities")
        .iter()
        .find(|e| e["id"] == "robot/tool")
        .expect("drill");
    let tip = drill["cylinders"]
        .as_array()
        .expect("cylinders")
        .iter()
        .map(|c| c["pose"]["position"]["z"].as_f64().expect("z") + c["size"]["z"].as_f64().expect("len") / 2.0)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((tip - 0.130).abs() < 1e-6, "{tip}");
}

#[test]
fn the_urdf_is_attached_and_tf_is_its_frame_tree_ending_at_the_recorded_tcp() {
    let rec = recorded();
    let data = std::fs::read(&rec.mcap).expect("mcap");
    let summary = mcap::Summary::read(&data).expect("summary").expect("indexed file");
    let urdf = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == "robot.urdf")
        .map(|a| mcap::read::attachment(&data, a).expect("attachment"))
        .expect("robot.urdf attached");
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    assert_eq!(urdf.media_type, "application/xml");
    assert_eq!(
        String::from_utf8(urdf.data.into_owned()).expect("utf-8"),
        iiwa14_urdf(&model)
    );

    // The URDF's joints, parent -> child.
    let text = iiwa14_urdf(&model);
    let mut urdf_edges = BTreeSet::new();
    for block in text.split("<joint ").skip(1) {
        let attr = |tag: &str| {
            let i = block.find(tag).expect("tag") + tag.len();
            block[i..].split('"').next().expect("value").to_string()
        };
        urdf_edges.insert((attr("<parent link=\""), attr("<child link=\"")));
    }
    let tf = messages("/tf");
    let tcp: BTreeMap<u64, Value> = messages("/robot/tcp")
        .into_iter()
        .map(|(t, m)| ((t * 1e3).round() as u64, m))
        .collect();
    let mut worst: f64 = 0.0;
    for (t, m) in tf.iter().step_by(50) {
        let mut parent_of = BTreeMap::new();
        let mut pose = BTreeMap::new();
        let edges: BTreeSet<(String, String)> = m["transforms"]
            .as_array()
            .expect("transforms")
            .iter()
            .map(|x| {
                let (p, c) = (
                    x["parent_frame_id"].as_str().expect("parent").to_string(),
                    x["child_frame_id"].as_str().expect("child").to_string(),
                );
                let v = |k: &str| x["translation"][k].as_f64().expect("number");
                let r = |k: &str| x["rotation"][k].as_f64().expect("number");
                let q = UnitQuaternion::from_quaternion(Quaternion::new(r("w"), r("x"), r("y"), r("z")));
                pose.insert(c.clone(), (Vector3::new(v("x"), v("y"), v("z")), q));
                parent_of.insert(c.clone(), p.clone());
                (p, c)
            })
            .collect();
        assert_eq!(edges, urdf_edges, "t = {t}");
        // Compose world <- tcp.
        let mut frame = frames::TCP.to_string();
        let (mut p, mut q) = (Vector3::zeros(), UnitQuaternion::identity());
        while let Some(parent) = parent_of.get(&frame) {
            let (pp, pq) = pose[&frame];
            p = pp + pq * p;
            q = pq * q;
            frame = parent.clone();
        }
        assert_eq!(frame, frames::WORLD);
        let want = &tcp[&((t * 1e3).round() as u64)];
        let wp = Vector3::new(
            want["pos"][0].as_f64().expect("x"),
            want["pos"][1].as_f64().expect("y"),
            want["pos"][2].as_f64().expect("z"),
        );
        let w = |i: usize| want["quat"][i].as_f64().expect("quat");
        let wq = UnitQuaternion::from_quaternion(Quaternion::new(w(0), w(1), w(2), w(3)));
        worst = worst.max((p - wp).norm());
        // f32 digits in each of the 12 transforms: well below 1e-5 m and 1e-5 rad.
        assert!((p - wp).norm() < 1e-5, "t = {t}: {p:?} vs {wp:?}");
        assert!(q.angle_to(&wq) < 1e-5, "t = {t}: {}", q.angle_to(&wq));
    }
    println!("{} TF messages; composed TCP vs /robot/tcp: {worst:e} m", tf.len());
}

/// Resolves a Foxglove message path's field part (`.a.b[0][1]`) in a JSON message.
fn resolve<'a>(msg: &'a Value, fields: &str) -> Option<&'a Value> {
    let mut v = msg;
    for part in fields.split('.').filter(|p| !p.is_empty()) {
        let (name, rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        v = v.get(name)?;
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            let i: usize = idx.trim_end_matches(']').parse().ok()?;
            v = v.get(i)?;
        }
    }
    Some(v)
}

#[test]
fn the_shipped_foxglove_layout_shows_what_the_recording_has() {
    let text = std::fs::read_to_string(repo().join("viewer/pathsnap.foxglove-layout.json")).expect("layout file");
    let layout: Value = serde_json::from_str(&text).expect("layout JSON");
    let config = layout["configById"].as_object().expect("configById");
    // Every panel of the mosaic has a configuration, and every configuration is placed.
    fn leaves(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::String(s) => out.push(s.clone()),
            Value::Object(o) => {
                assert!(matches!(o["direction"].as_str(), Some("row" | "column")));
                leaves(&o["first"], out);
                leaves(&o["second"], out);
            }
            other => panic!("bad layout node {other}"),
        }
    }
    let mut placed = Vec::new();
    leaves(&layout["layout"], &mut placed);
    placed.sort();
    let mut configured: Vec<String> = config.keys().cloned().collect();
    configured.sort();
    assert_eq!(placed, configured);
    let kinds: BTreeSet<&str> = placed.iter().filter_map(|p| p.split('!').next()).collect();
    assert_eq!(kinds, BTreeSet::from(["3D", "Log", "Plot"]));
    // The 3D panel shows the scene topics and /log is the Log panel's topic.
    for topic in ["/scene/static", "/scene", "/tf"] {
        assert_eq!(config["3D!robot"]["topics"][topic]["visible"], true, "{topic}");
        assert!(!messages(topic).is_empty(), "{topic} is recorded");
    }
    assert_eq!(config["Log!log"]["topicToRender"], "/log");
    assert!(!messages("/log").is_empty());
    // Every plotted message path resolves to a number in the recorded messages.
    let mut cache: BTreeMap<String, Value> = BTreeMap::new();
    let mut n = 0;
    for (id, panel) in config.iter().filter(|(id, _)| id.starts_with("Plot!")) {
        for p in panel["paths"].as_array().expect("paths") {
            let path = p["value"].as_str().expect("value");
            let split = path[1..].find('.').map(|i| i + 1).expect("topic.field");
            let (topic, fields) = path.split_at(split);
            let msg = cache
                .entry(topic.to_string())
                .or_insert_with(|| messages(topic).last().map(|(_, m)| m.clone()).unwrap_or(Value::Null));
            let v = resolve(msg, fields).unwrap_or_else(|| panic!("{id}: {path} does not resolve"));
            assert!(v.is_number(), "{id}: {path} is {v}");
            n += 1;
        }
    }
    assert!(n >= 20, "{n} plotted signals");
}
