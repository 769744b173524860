//! Snap-In weighting factors: the sigmoid (4.5), the damping weight (4.10) and the per-path
//! combination of translational and rotational weights (docs/thesis.md on (5.1)).

use crate::params::WeightCombination;

/// `mu(d) = 1 - 1 / (1 + exp(-2 c (d / d0 - 1)))` (4.5): 1 near the path, 0.5 at `d0`, 0 far away.
#[inline]
pub fn sigmoid_weight(d: f64, d0: f64, c: f64) -> f64 {
    if !d.is_finite() {
        return 0.0;
    }
    let x = -2.0 * c * (d / d0 - 1.0);
    // 1 - 1/(1+e^x) = e^x / (1 + e^x) = 1 / (1 + e^-x), computed without overflow.
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// `nu(mu) = 1 - 1 / (1 + exp(-2 c_dam (mu / 0.5 - 1)))` (4.10): 1 when no path attracts.
#[inline]
pub fn damping_weight(mu: f64, c_dam: f64) -> f64 {
    sigmoid_weight(mu, 0.5, c_dam)
}

/// The distance at which `mu` falls to `level` (inverse of (4.5)):
/// `d = d0 (1 - ln(level / (1 - level)) / (2 c))`.
pub fn distance_at_weight(level: f64, d0: f64, c: f64) -> f64 {
    d0 * (1.0 - (level / (1.0 - level)).ln() / (2.0 * c))
}

/// `mu_i` from `mu_t,i` and `mu_r,i`.
#[inline]
pub fn combine(mu_t: f64, mu_r: f64, how: WeightCombination) -> f64 {
    match how {
        WeightCombination::Min => mu_t.min(mu_r),
        WeightCombination::Max => mu_t.max(mu_r),
        WeightCombination::Product => mu_t * mu_r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigmoid_has_the_documented_shape() {
        assert!((sigmoid_weight(0.04, 0.04, 2.5) - 0.5).abs() < 1e-15);
        assert!(sigmoid_weight(0.0, 0.04, 2.5) > 0.99);
        assert!(sigmoid_weight(1.0, 0.04, 2.5) < 1e-20);
        assert_eq!(sigmoid_weight(f64::INFINITY, 0.04, 2.5), 0.0);
        // docs/thesis.md: mu = 0.95 at d/d0 = 1 - ln 19 / (2c): 0.041 for d0_r = 0.1, c = 2.5.
        let d = distance_at_weight(0.95, 0.1, 2.5);
        assert!((d - 0.041).abs() < 5e-4, "{d}");
        assert!((sigmoid_weight(d, 0.1, 2.5) - 0.95).abs() < 1e-12);
        assert!(damping_weight(0.0, 16.0) > 0.999 && damping_weight(1.0, 16.0) < 1e-6);
    }

    #[test]
    fn sigmoid_is_exact_at_both_extremes_of_a_steep_slope() {
        // c = 500 puts the exponent at +-1000, beyond exp's range (709.8): each branch must
        // take the form that does not overflow, giving exactly 1 on the path and 0 far off.
        assert_eq!(sigmoid_weight(0.0, 0.04, 500.0), 1.0);
        assert_eq!(sigmoid_weight(0.08, 0.04, 500.0), 0.0);
        // And the two forms agree where both are finite: mu(d) + mu(2 d0 - d) = 1.
        for d in [0.0, 0.01, 0.03, 0.039] {
            let s = sigmoid_weight(d, 0.04, 2.5) + sigmoid_weight(0.08 - d, 0.04, 2.5);
            assert!((s - 1.0).abs() < 1e-15, "d {d}: {s}");
        }
    }

    #[test]
    fn the_combinations_are_min_max_and_product() {
        use WeightCombination::*;
        assert_eq!(combine(0.5, 0.4, Min), 0.4);
        assert_eq!(combine(0.5, 0.4, Max), 0.5);
        assert_eq!(combine(0.5, 0.4, Product), 0.2);
    }
}
