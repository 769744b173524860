//! `docs/cell.md` describes the reference cell with the code's numbers: its tables of holes,
//! panels, drilling paths and start poses are read back and compared with `sim::reference`
//! and `pathsnap_plant::reference_cell_panels`, so the document cannot drift from the code.

use nalgebra::Vector3;
use pathsnap_plant::reference_cell_panels;
use pathsnap_sim::reference::{quat_from_euler_deg, HOLES, PATH_AFTER, PATH_BEFORE};

fn doc() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/cell.md")).expect("docs/cell.md")
}

/// The data rows (cells split at `|`) of the first table after the heading `## {title}`.
fn table(doc: &str, title: &str) -> Vec<Vec<String>> {
    let start = doc
        .find(&format!("## {title}\n"))
        .unwrap_or_else(|| panic!("no section {title}"));
    doc[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2) // header and separator
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

/// The numbers of the first `( ... )` in a cell.
fn tuple(cell: &str) -> Vec<f64> {
    let open = cell.find('(').unwrap_or_else(|| panic!("no tuple in {cell:?}"));
    let close = open + cell[open..].find(')').expect("closing )");
    cell[open + 1..close]
        .split(',')
        .map(|x| x.trim().parse().unwrap_or_else(|_| panic!("not a number in {cell:?}")))
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{what}: doc {a:?} vs code {b:?}");
    }
}

#[test]
fn the_hole_table_is_the_code_s() {
    let rows = table(&doc(), "Holes");
    assert_eq!(rows.len(), HOLES.len());
    for (i, (row, h)) in rows.iter().zip(HOLES.iter()).enumerate() {
        assert_eq!(row[0], (i + 1).to_string());
        close(&tuple(&row[2]), &h.pos, 0.0, &format!("hole {} position", i + 1));
        close(
            &tuple(&row[4]),
            &h.euler_zyz_deg,
            0.0,
            &format!("hole {} Euler angles", i + 1),
        );
        let axis = quat_from_euler_deg(h.euler_zyz_deg) * Vector3::z();
        close(
            &tuple(&row[3]),
            axis.as_slice(),
            5e-4,
            &format!("hole {} drill axis", i + 1),
        );
    }
}

#[test]
fn the_panel_table_is_the_code_s() {
    let rows = table(&doc(), "Panels");
    let panels = reference_cell_panels();
    assert_eq!(rows.len(), panels.len());
    for (i, (row, p)) in rows.iter().zip(&panels).enumerate() {
        let what = |f: &str| format!("panel {} {f}", i + 1);
        close(&tuple(&row[1]), p.center.as_slice(), 0.0, &what("centre"));
        close(&tuple(&row[2]), p.normal.as_slice(), 5e-4, &what("normal"));
        close(&tuple(&row[3]), p.u_axis.as_slice(), 5e-4, &what("u axis"));
        assert_eq!(row[4], format!("{} x {}", p.width, p.height), "{}", what("size"));
        assert_eq!(row[5], format!("{} mm", p.thickness * 1e3), "{}", what("thickness"));
    }
}

#[test]
fn the_drilling_path_table_follows_the_code_s_rule() {
    let rows = table(&doc(), "Drilling paths");
    assert_eq!(rows.len(), HOLES.len());
    for (i, (row, h)) in rows.iter().zip(HOLES.iter()).enumerate() {
        assert_eq!(row[0], format!("`hole{}`", i + 1));
        let axis = quat_from_euler_deg(h.euler_zyz_deg) * Vector3::z();
        let tip = Vector3::from(h.pos);
        let (start, end) = (tip - PATH_BEFORE * axis, tip + PATH_AFTER * axis);
        // The document rounds to 0.1 mm.
        close(&tuple(&row[1]), start.as_slice(), 5e-5, &format!("hole{} start", i + 1));
        close(&tuple(&row[2]), end.as_slice(), 5e-5, &format!("hole{} end", i + 1));
        assert_eq!(row[3], format!("{:.2} m", PATH_BEFORE + PATH_AFTER));
    }
    let text = doc();
    assert!(text.contains(&format!("**{} cm before**", PATH_BEFORE * 100.0)));
    assert!(text.contains(&format!("**{} cm past**", PATH_AFTER * 100.0)));
}

#[test]
fn the_start_poses_are_the_code_s() {
    let rows = table(&doc(), "Start poses");
    assert!(rows.len() >= HOLES.len());
    for (i, h) in HOLES.iter().enumerate() {
        assert_eq!(rows[i][0], (i + 1).to_string());
        close(
            &tuple(&rows[i][1]),
            &h.q_before_deg,
            0.0,
            &format!("joints before hole {}", i + 1),
        );
    }
    // The default start of a cell is the pose before hole 1.
    let q0 = pathsnap_sim::CellConfig::default().q0;
    close(
        &q0,
        &HOLES[0].q_before_deg.map(f64::to_radians),
        1e-15,
        "the default start pose",
    );
}
