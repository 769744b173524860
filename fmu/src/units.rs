//! Unit definitions (`<UnitDefinitions>`): name -> SI base-unit exponents.
//!
//! Every unit used by a variable must be in [`KNOWN_UNITS`] or supplied by the model via
//! [`crate::ModelInfo::extra_units`]. Only units that are actually used are written.

/// Exponents of the SI base units (plus `rad`) and the affine conversion
/// `value_SI = factor * value + offset`, as in FMI 2.0 `<BaseUnit>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    /// kilogram exponent
    pub kg: i32,
    /// metre exponent
    pub m: i32,
    /// second exponent
    pub s: i32,
    /// ampere exponent
    pub a: i32,
    /// kelvin exponent
    pub k: i32,
    /// mole exponent
    pub mol: i32,
    /// candela exponent
    pub cd: i32,
    /// radian exponent
    pub rad: i32,
    /// factor
    pub factor: f64,
    /// offset
    pub offset: f64,
}

impl BaseUnit {
    /// Dimensionless, factor 1.
    pub const ONE: BaseUnit = BaseUnit {
        kg: 0,
        m: 0,
        s: 0,
        a: 0,
        k: 0,
        mol: 0,
        cd: 0,
        rad: 0,
        factor: 1.0,
        offset: 0.0,
    };

    const fn e(kg: i32, m: i32, s: i32, a: i32, k: i32, rad: i32, factor: f64) -> BaseUnit {
        BaseUnit {
            kg,
            m,
            s,
            a,
            k,
            mol: 0,
            cd: 0,
            rad,
            factor,
            offset: 0.0,
        }
    }

    /// The non-zero exponents / non-default factor and offset as XML attributes in
    /// schema order.
    pub fn attributes(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        for (name, e) in [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("A", self.a),
            ("K", self.k),
            ("mol", self.mol),
            ("cd", self.cd),
            ("rad", self.rad),
        ] {
            if e != 0 {
                out.push((name, e.to_string()));
            }
        }
        if self.factor != 1.0 {
            out.push(("factor", crate::variables::format_real(self.factor)));
        }
        if self.offset != 0.0 {
            out.push(("offset", crate::variables::format_real(self.offset)));
        }
        out
    }
}

/// A named unit.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitDefinition {
    /// Unit name as used in `unit="..."`.
    pub name: String,
    /// Its base-unit expression.
    pub base: BaseUnit,
}

impl UnitDefinition {
    /// New unit definition.
    pub fn new(name: impl Into<String>, base: BaseUnit) -> UnitDefinition {
        UnitDefinition {
            name: name.into(),
            base,
        }
    }
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Units known to the layer (Modelica-style names): `(name, kg, m, s, A, K, rad, factor)`.
pub const KNOWN_UNITS: &[(&str, BaseUnit)] = &[
    ("1", BaseUnit::ONE),
    ("rad", BaseUnit::e(0, 0, 0, 0, 0, 1, 1.0)),
    ("deg", BaseUnit::e(0, 0, 0, 0, 0, 1, DEG)),
    ("m", BaseUnit::e(0, 1, 0, 0, 0, 0, 1.0)),
    ("mm", BaseUnit::e(0, 1, 0, 0, 0, 0, 1e-3)),
    ("s", BaseUnit::e(0, 0, 1, 0, 0, 0, 1.0)),
    ("ms", BaseUnit::e(0, 0, 1, 0, 0, 0, 1e-3)),
    ("Hz", BaseUnit::e(0, 0, -1, 0, 0, 0, 1.0)),
    ("kg", BaseUnit::e(1, 0, 0, 0, 0, 0, 1.0)),
    ("N", BaseUnit::e(1, 1, -2, 0, 0, 0, 1.0)),
    ("N.m", BaseUnit::e(1, 2, -2, 0, 0, 0, 1.0)),
    ("J", BaseUnit::e(1, 2, -2, 0, 0, 0, 1.0)),
    ("W", BaseUnit::e(1, 2, -3, 0, 0, 0, 1.0)),
    ("A", BaseUnit::e(0, 0, 0, 1, 0, 0, 1.0)),
    ("V", BaseUnit::e(1, 2, -3, -1, 0, 0, 1.0)),
    ("K", BaseUnit::e(0, 0, 0, 0, 1, 0, 1.0)),
    ("rad/s", BaseUnit::e(0, 0, -1, 0, 0, 1, 1.0)),
    ("rad/s2", BaseUnit::e(0, 0, -2, 0, 0, 1, 1.0)),
    ("deg/s", BaseUnit::e(0, 0, -1, 0, 0, 1, DEG)),
    ("m/s", BaseUnit::e(0, 1, -1, 0, 0, 0, 1.0)),
    ("m/s2", BaseUnit::e(0, 1, -2, 0, 0, 0, 1.0)),
    ("kg.m2", BaseUnit::e(1, 2, 0, 0, 0, 0, 1.0)),
    ("N/m", BaseUnit::e(1, 0, -2, 0, 0, 0, 1.0)),
    ("N.s/m", BaseUnit::e(1, 0, -1, 0, 0, 0, 1.0)),
    ("N.m/rad", BaseUnit::e(1, 2, -2, 0, 0, -1, 1.0)),
    ("N.m.s/rad", BaseUnit::e(1, 2, -1, 0, 0, -1, 1.0)),
    ("N.m/A", BaseUnit::e(1, 2, -2, -1, 0, 0, 1.0)),
    ("1/s", BaseUnit::e(0, 0, -1, 0, 0, 0, 1.0)),
    ("1/(N.s)", BaseUnit::e(-1, -1, 1, 0, 0, 0, 1.0)),
    ("1/(m.s)", BaseUnit::e(0, -1, -1, 0, 0, 0, 1.0)),
];

/// Looks a unit up in [`KNOWN_UNITS`].
pub fn known_unit(name: &str) -> Option<UnitDefinition> {
    KNOWN_UNITS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, b)| UnitDefinition::new(*n, *b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_units_are_unique_and_expressive() {
        let mut names: Vec<&str> = KNOWN_UNITS.iter().map(|(n, _)| *n).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len());
        let nm = known_unit("N.m.s/rad").expect("known");
        assert_eq!(
            nm.base.attributes(),
            vec![
                ("kg", "1".to_string()),
                ("m", "2".to_string()),
                ("s", "-1".to_string()),
                ("rad", "-1".to_string())
            ]
        );
        assert!(known_unit("furlong").is_none());
    }
}
