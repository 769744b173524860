//! The belief system (4.32)-(4.38) with the winner-take-all update of Algorithm 1 (with the
//! fixes of docs/thesis.md) and discrete-time integration that keeps every belief in [0, 1] and their sum
//! at 1.

/// A belief equal to 1 within this tolerance counts as 1 (Algorithm 1, line 2).
const ONE: f64 = 1.0 - 1e-12;

/// Algorithm 1, `bdot = Omega(b, bhat_dot)`, with the fixes of docs/thesis.md: the early return sets
/// the *rates* to zero; a belief at zero is not decreased; the winner's rate is corrected so
/// the rates sum to zero. Writes into `rates`. At most one rate is positive.
pub fn winner_take_all(b: &[f64], bhat: &[f64], rates: &mut [f64]) {
    let n = b.len();
    debug_assert!(bhat.len() == n && rates.len() == n);
    rates.fill(0.0);
    if n < 2 {
        return;
    }
    // w = argmax bhat (first on ties), v = argmax over the rest.
    let mut w = 0;
    for i in 1..n {
        if bhat[i] > bhat[w] {
            w = i;
        }
    }
    if b[w] >= ONE {
        return;
    }
    let mut v = if w == 0 { 1 } else { 0 };
    for i in 0..n {
        if i != w && bhat[i] > bhat[v] {
            v = i;
        }
    }
    let mean = 0.5 * (bhat[w] + bhat[v]);
    for i in 0..n {
        let r = bhat[i] - mean;
        rates[i] = if r < 0.0 && b[i] <= 0.0 { 0.0 } else { r };
    }
    let sum: f64 = rates.iter().sum();
    rates[w] -= sum;
}

/// Beliefs over `n` paths (`clone_from` reuses the allocations).
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Beliefs {
    /// The beliefs, in [0, 1], summing to 1.
    pub b: Vec<f64>,
    /// Their rates of the last update [1/s].
    pub rates: Vec<f64>,
}

crate::clone_reusing!(Beliefs { b, rates });

impl Beliefs {
    /// All belief on path `active`.
    pub fn one_hot(n: usize, active: usize) -> Self {
        let mut b = vec![0.0; n];
        if active < n {
            b[active] = 1.0;
        }
        Self { b, rates: vec![0.0; n] }
    }

    /// Sets all belief on `active` (allocation-free).
    pub fn reset_to(&mut self, active: usize) {
        self.b.fill(0.0);
        if active < self.b.len() {
            self.b[active] = 1.0;
        }
        self.rates.fill(0.0);
    }

    /// One update with desired rates `bhat` over `dt`: Algorithm 1, explicit Euler, then each
    /// belief clamped to [0, 1] and the vector renormalised to sum 1 (docs/thesis.md on (4.35)).
    pub fn update(&mut self, dt: f64, bhat: &[f64]) {
        winner_take_all(&self.b, bhat, &mut self.rates);
        for (b, r) in self.b.iter_mut().zip(&self.rates) {
            *b = (*b + dt * r).clamp(0.0, 1.0);
        }
        let sum: f64 = self.b.iter().sum();
        if sum > 0.0 {
            for b in &mut self.b {
                *b /= sum;
            }
        }
    }

    /// The path with the largest belief.
    pub fn leader(&self) -> usize {
        let mut w = 0;
        for i in 1..self.b.len() {
            if self.b[i] > self.b[w] {
                w = i;
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_prediction_of_the_errata() {
        // Active path 0 with b = 1, candidate 1, other path 2. A push F at the candidate with
        // switching force S: mismatches f = (F, |F - S|, F); bhat = -eps_f f.
        let (eps, s): (f64, f64) = (4.0, 80.0);
        for f in [35.0f64, 60.0, 100.0] {
            let bhat = [-eps * f, -eps * (f - s).abs(), -eps * f];
            let mut rates = [0.0; 3];
            winner_take_all(&[1.0, 0.0, 0.0], &bhat, &mut rates);
            let expected = if f < s / 2.0 {
                0.0
            } else {
                eps * (f - (f - s).abs()) / 2.0
            };
            assert!((rates[1] - expected).abs() < 1e-12, "F = {f}: {rates:?}");
            assert!(rates.iter().sum::<f64>().abs() < 1e-12);
            assert_eq!(rates[2], 0.0);
        }
        // Not yet at 1 and F < S / 2: the active path wins and takes belief back from the
        // candidate at eps_f (S - 2F) (the winner ties with the other path, so the mean of the
        // two largest desired rates is the winner's own).
        let f = 35.0;
        let bhat = [-eps * f, -eps * (f - s).abs(), -eps * f];
        let mut rates = [0.0; 3];
        winner_take_all(&[0.7, 0.3, 0.0], &bhat, &mut rates);
        let back = eps * (s - 2.0 * f);
        assert!(
            (rates[0] - back).abs() < 1e-12 && (rates[1] + back).abs() < 1e-12 && rates[2] == 0.0,
            "{rates:?}"
        );
        // Above S / 2 the candidate grows at eps_f (2F - S) / 2 and the others pay for it.
        let f = 60.0;
        let bhat = [-eps * f, -eps * (f - s).abs(), -eps * f];
        winner_take_all(&[0.7, 0.3, 0.0], &bhat, &mut rates);
        assert!((rates[1] - eps * (2.0 * f - s) / 2.0).abs() < 1e-12, "{rates:?}");
        assert!(rates[0] < 0.0 && rates[2] == 0.0);
        // A belief already at 1 does not change.
        let mut rates = [0.0; 3];
        winner_take_all(&[0.0, 1.0, 0.0], &[-1.0, 0.0, -2.0], &mut rates);
        assert_eq!(rates, [0.0; 3]);
    }
    #[test]
    fn a_belief_within_1e_12_of_one_counts_as_one() {
        // Algorithm 1, line 2: no rate when the winner's belief is 1 (to within 1e-12)...
        let mut rates = [0.0; 2];
        winner_take_all(&[1.0 - 5e-13, 5e-13], &[1.0, 0.0], &mut rates);
        assert_eq!(rates, [0.0; 2]);
        // ...but a winner 1e-11 below 1 still takes the rest: rates +-(1 - 0) / 2.
        winner_take_all(&[1.0 - 1e-11, 1e-11], &[1.0, 0.0], &mut rates);
        assert_eq!(rates, [0.5, -0.5]);
    }

    #[test]
    fn ties_go_to_the_first_path() {
        // Paths 0 and 1 tie for the largest desired rate; path 2 pays. The winner is the first
        // of the two, and its rate is corrected so the rates sum to zero: (0 + 1, 0, -1).
        let mut rates = [0.0; 3];
        winner_take_all(&[0.4, 0.4, 0.2], &[1.0, 1.0, 0.0], &mut rates);
        assert_eq!(rates, [1.0, 0.0, -1.0]);
        let b = Beliefs {
            b: vec![0.25, 0.5, 0.5],
            rates: vec![0.0; 3],
        };
        assert_eq!(b.leader(), 1);
    }

    #[test]
    fn an_index_outside_the_paths_leaves_no_belief_and_updates_keep_it_finite() {
        let mut b = Beliefs::one_hot(2, 0);
        b.reset_to(2);
        assert_eq!((b.b.clone(), b.rates.clone()), (vec![0.0; 2], vec![0.0; 2]));
        assert_eq!(Beliefs::one_hot(2, 2).b, vec![0.0; 2]);
        // Nothing to renormalise: the beliefs stay zero (not 0/0).
        b.update(1e-3, &[0.0, 0.0]);
        assert_eq!(b.b, vec![0.0; 2]);
    }
}
