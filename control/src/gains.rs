//! The tunable gains by name: one table of the parameters a co-simulation master or a sweep
//! changes while the controller runs, each with its dotted path in [`ControllerParams`] (as
//! `--set` and the scenarios' `set_param` address it), unit, meaning and axes.
//!
//! A gain may stand for several entries of an array (`k_t` for the perpendicular and binormal
//! stiffness `impedance.stiffness[1]` and `[2]`, `k_r` for the three rotational ones): setting
//! it sets every entry, reading it gives the largest entry, which is what the controller itself
//! takes for that gain ([`Impedance::k_transversal`](crate::params::Impedance::k_transversal)
//! in the Snap-In bound (4.20), say) and equals the value set when all entries were set
//! together. Setting one entry alone is a dotted path of its own (`impedance.stiffness[1]`).

use crate::params::ControllerParams;

/// One tunable gain.
#[derive(Debug, Clone, Copy)]
pub struct Gain {
    /// The name of the controller FMU's variable.
    pub name: &'static str,
    /// The dotted path of the field in [`ControllerParams`] (serde names).
    pub path: &'static str,
    /// The entries of an array field the gain stands for; empty for a scalar field.
    pub axes: &'static [usize],
    /// The unit (FMI unit syntax).
    pub unit: &'static str,
    /// What it is, with the thesis's symbol and equation.
    pub meaning: &'static str,
    field: fn(&mut ControllerParams) -> &mut [f64],
}

impl Gain {
    /// The dotted paths `--set` and `set_param` take for it: `path[i]` for each axis, or `path`.
    pub fn set_paths(&self) -> Vec<String> {
        if self.axes.is_empty() {
            vec![self.path.to_string()]
        } else {
            self.axes.iter().map(|i| format!("{}[{i}]", self.path)).collect()
        }
    }

    /// Its value in `p`: the largest of its entries.
    pub fn get(&self, p: &ControllerParams) -> f64 {
        let mut p = *p;
        let f = (self.field)(&mut p);
        if self.axes.is_empty() {
            f[0]
        } else {
            self.axes.iter().map(|&i| f[i]).fold(f64::NEG_INFINITY, f64::max)
        }
    }

    /// Sets every entry it stands for to `v`.
    pub fn set(&self, p: &mut ControllerParams, v: f64) {
        let f = (self.field)(p);
        if self.axes.is_empty() {
            f[0] = v;
        } else {
            for &i in self.axes {
                f[i] = v;
            }
        }
    }
}

/// `p` with each `(gain, value)` of `set` set ([`Gain::set`]), in order.
pub fn with_gains<'a>(mut p: ControllerParams, set: impl IntoIterator<Item = (&'a Gain, f64)>) -> ControllerParams {
    for (g, v) in set {
        g.set(&mut p, v);
    }
    p
}

/// Every gain's value in `p` ([`Gain::get`]), in the table's order: "k_par 1500, k_t 3000,
/// ...", for logs.
pub fn listed(p: &ControllerParams) -> String {
    let each: Vec<String> = GAINS.iter().map(|g| format!("{} {}", g.name, g.get(p))).collect();
    each.join(", ")
}

const TRANSVERSAL: &[usize] = &[1, 2];
const ROTATIONAL: &[usize] = &[3, 4, 5];

macro_rules! gain {
    ($name:literal, $path:literal, $axes:expr, $unit:literal, $meaning:literal, |$p:ident| $field:expr) => {
        Gain {
            name: $name,
            path: $path,
            axes: $axes,
            unit: $unit,
            meaning: $meaning,
            field: |$p| $field,
        }
    };
}

/// The tunable gains, in the order of the controller FMU's variables.
pub const GAINS: [Gain; 14] = [
    gain!(
        "k_par",
        "impedance.stiffness",
        &[0],
        "N/m",
        "Path impedance stiffness along the path K_par",
        |p| &mut p.impedance.stiffness[..]
    ),
    gain!(
        "k_t",
        "impedance.stiffness",
        TRANSVERSAL,
        "N/m",
        "Transversal path impedance stiffness K_perp = K_bin",
        |p| &mut p.impedance.stiffness[..]
    ),
    gain!(
        "k_r",
        "impedance.stiffness",
        ROTATIONAL,
        "N.m",
        "Rotational path impedance stiffness (on the quaternion error vector), all three axes",
        |p| &mut p.impedance.stiffness[..]
    ),
    gain!(
        "d_par",
        "impedance.damping",
        &[0],
        "N.s/m",
        "Path impedance damping along the path D_par",
        |p| &mut p.impedance.damping[..]
    ),
    gain!(
        "d_t",
        "impedance.damping",
        TRANSVERSAL,
        "N.s/m",
        "Transversal path impedance damping D_perp = D_bin",
        |p| &mut p.impedance.damping[..]
    ),
    gain!(
        "d_r",
        "impedance.damping",
        ROTATIONAL,
        "N.m.s/rad",
        "Rotational path impedance damping, all three axes",
        |p| &mut p.impedance.damping[..]
    ),
    gain!(
        "snap_d0_t",
        "snap.d0_t",
        &[],
        "m",
        "Path Snap-In distance d_0,t where the weight is 0.5 (4.5)",
        |p| std::slice::from_mut(&mut p.snap.d0_t)
    ),
    gain!(
        "snap_c_t",
        "snap.c_t",
        &[],
        "1",
        "Path Snap-In weight slope c_t (4.5)",
        |p| std::slice::from_mut(&mut p.snap.c_t)
    ),
    gain!(
        "snap_d0_r",
        "snap.d0_r",
        &[],
        "1",
        "Snap-In rotational distance d_0,r where the weight is 0.5 (4.5)",
        |p| std::slice::from_mut(&mut p.snap.d0_r)
    ),
    gain!(
        "snap_c_r",
        "snap.c_r",
        &[],
        "1",
        "Snap-In rotational weight slope c_r (4.5)",
        |p| std::slice::from_mut(&mut p.snap.c_r)
    ),
    gain!(
        "switch_b_th",
        "switch.b_th",
        &[],
        "1",
        "Path Switch belief threshold b_th that starts a transition",
        |p| std::slice::from_mut(&mut p.switch.b_th)
    ),
    gain!(
        "switch_eps_f",
        "switch.eps_f",
        &[],
        "1/(N.s)",
        "Path Switch force-based adaptation gain eps_f (4.38)",
        |p| std::slice::from_mut(&mut p.switch.eps_f)
    ),
    gain!(
        "switch_eps_d",
        "switch.eps_d",
        &[],
        "1/(m.s)",
        "Path Switch distance-based adaptation gain eps_d (4.34)",
        |p| std::slice::from_mut(&mut p.switch.eps_d)
    ),
    gain!(
        "observer_gain",
        "observer.gain",
        &[],
        "1/s",
        "Momentum observer gain K_O (4.25)",
        |p| std::slice::from_mut(&mut p.observer.gain)
    ),
];

/// The gain of FMU variable `name`.
pub fn gain(name: &str) -> Option<&'static Gain> {
    GAINS.iter().find(|g| g.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::Preset;

    /// The value at a dotted path with `[i]` entries, read from the serde JSON of `p`: the
    /// addressing `--set` uses, independent of the table's field accessors.
    fn at_path(p: &ControllerParams, path: &str) -> f64 {
        let mut v = serde_json::to_value(p).expect("json");
        for part in path.split('.') {
            let (key, index) = match part.split_once('[') {
                Some((k, rest)) => (k, Some(rest.trim_end_matches(']').parse::<usize>().expect("index"))),
                None => (part, None),
            };
            v = v[key].clone();
            if let Some(i) = index {
                v = v[i].clone();
            }
        }
        v.as_f64().unwrap_or_else(|| panic!("{path} is not a number"))
    }

    #[test]
    fn gains_set_in_order_and_listed_by_their_values() {
        let base = Preset::PathSwitch.params();
        let (k_t, k_r) = (gain("k_t").expect("k_t"), gain("k_r").expect("k_r"));
        // A later entry for the same gain wins.
        let p = with_gains(base, [(k_t, 100.0), (k_r, 7.5), (k_t, 250.0)]);
        assert_eq!(p.impedance.stiffness[1], 250.0);
        assert_eq!(p.impedance.stiffness[2], 250.0);
        assert_eq!(at_path(&p, "impedance.stiffness[3]"), 7.5);
        assert_eq!(with_gains(base, []), base);
        let listed = listed(&p);
        let parts: Vec<&str> = listed.split(", ").collect();
        assert_eq!(parts.len(), GAINS.len());
        for (part, g) in parts.iter().zip(&GAINS) {
            let (name, value) = part.split_once(' ').expect("name value");
            assert_eq!(name, g.name);
            assert_eq!(value.parse::<f64>().expect("number"), g.get(&p), "{name}");
        }
        assert!(listed.starts_with(&format!("k_par {}, k_t 250, k_r 7.5", base.impedance.stiffness[0])));
    }

    #[test]
    fn every_gain_sets_exactly_its_dotted_paths() {
        for preset in [Preset::TeachIn, Preset::SnapIn, Preset::PathSwitch] {
            let base = preset.params();
            for g in &GAINS {
                let mut p = base;
                let v = 1234.5 + g.axes.len() as f64;
                g.set(&mut p, v);
                let paths = g.set_paths();
                for path in &paths {
                    assert_eq!(at_path(&p, path), v, "{} -> {path}", g.name);
                }
                assert_eq!(g.get(&p), v, "{}", g.name);
                // Nothing else changed: restoring the addressed entries gives the preset back.
                let mut back = serde_json::to_value(p).expect("json");
                let orig = serde_json::to_value(base).expect("json");
                for path in &paths {
                    let (head, last) = path.rsplit_once('.').map_or(("", path.as_str()), |(h, l)| (h, l));
                    let mut node = &mut back;
                    for k in head.split('.').filter(|k| !k.is_empty()) {
                        node = &mut node[k];
                    }
                    match last.split_once('[') {
                        Some((k, i)) => {
                            let i: usize = i.trim_end_matches(']').parse().expect("index");
                            node[k][i] = serde_json::json!(at_path(&base, path));
                        }
                        None => node[last] = serde_json::json!(at_path(&base, path)),
                    }
                }
                assert_eq!(back, orig, "{} changed more than {paths:?}", g.name);
            }
        }
    }

    #[test]
    fn a_group_reads_as_the_controllers_own_value_of_it() {
        let mut p = Preset::SnapIn.params();
        p.impedance.stiffness[1] = 300.0;
        p.impedance.stiffness[2] = 700.0;
        p.impedance.stiffness[3] = 20.0;
        p.impedance.stiffness[4] = 5.0;
        p.impedance.stiffness[5] = 9.0;
        let k_t = gain("k_t").expect("k_t");
        assert_eq!(k_t.get(&p), p.impedance.k_transversal());
        assert_eq!(k_t.get(&p), 700.0);
        let k_r = gain("k_r").expect("k_r");
        assert_eq!(k_r.get(&p), p.impedance.k_rotational());
        assert_eq!(gain("k_par").expect("k_par").get(&p), p.impedance.stiffness[0]);
        assert!(gain("k_q").is_none());
    }
}
