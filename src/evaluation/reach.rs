//! The fair reach criterion: when does a reproduction reach the attractor, measured against the
//! demonstration's own duration.
//!
//! A reproduction of demonstration `k` (duration `T_k`) that enters the reach ball at time `t_k` has the
//! *reach ratio* `rho_k = t_k / T_k`. It *reaches fairly* if `rho_k <= c` for the fair factor `c`
//! ([`super::EvalParams::fair_factor`], 3 by default): the rollout horizon is `c T_k` by default, so a
//! slow final approach inside the attractor blend (where the flow is the base's) is not mistaken for a
//! failure, while a reproduction that needs more than three times the demonstrated time is.

use super::Reproduction;
use crate::integrate::Outcome;

/// Reach counts and reach ratios of a set of reproductions (one system).
///
/// Counts add up over data sets ([`ReachStats::merge`]); the ratio statistics are kept as a sum and a
/// maximum so that merged means are means over all reached reproductions, not means of means.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReachStats {
    /// Reproductions run.
    pub rollouts: usize,
    /// Reproductions that entered the reach ball within the rollout horizon.
    pub reached: usize,
    /// Reached with `rho <= fair factor` (equal to `reached` when the horizon is the fair factor).
    pub fair: usize,
    /// Reached with `rho <= 1` (within the demonstration's own duration; the old protocol's count).
    pub within_duration: usize,
    /// Sum of `rho` over the reached reproductions.
    pub ratio_sum: f64,
    /// Largest `rho` over the reached reproductions (0 if none reached).
    pub ratio_max: f64,
}

impl ReachStats {
    /// Counts one reproduction: `rho = time / duration` if it reached. O(1).
    pub fn add(&mut self, rep: &Reproduction, fair_factor: f64) {
        self.rollouts += 1;
        let Some(rho) = rep.reach_ratio() else { return };
        self.reached += 1;
        self.fair += usize::from(rho <= fair_factor);
        self.within_duration += usize::from(rho <= 1.0);
        self.ratio_sum += rho;
        self.ratio_max = self.ratio_max.max(rho);
    }

    /// The statistics of `reps`. O(len).
    pub fn of(reps: &[Reproduction], fair_factor: f64) -> Self {
        let mut s = Self::default();
        for r in reps {
            s.add(r, fair_factor);
        }
        s
    }

    /// Adds another set's counts (sums) and ratios (sum, max). O(1).
    pub fn merge(&mut self, other: &Self) {
        self.rollouts += other.rollouts;
        self.reached += other.reached;
        self.fair += other.fair;
        self.within_duration += other.within_duration;
        self.ratio_sum += other.ratio_sum;
        self.ratio_max = self.ratio_max.max(other.ratio_max);
    }

    /// Mean `rho` over the reached reproductions, `None` if none reached.
    pub fn ratio_mean(&self) -> Option<f64> {
        (self.reached > 0).then(|| self.ratio_sum / self.reached as f64)
    }

    /// Whether every reproduction reached fairly.
    pub fn all_fair(&self) -> bool {
        self.fair == self.rollouts
    }
}

impl Reproduction {
    /// `rho = time to reach / demonstration duration`, `None` unless the rollout reached the ball.
    pub fn reach_ratio(&self) -> Option<f64> {
        (self.outcome == Outcome::Reached && self.duration > 0.0).then(|| self.time / self.duration)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rep(outcome: Outcome, time: f64, duration: f64) -> Reproduction {
        Reproduction { points: vec![[0.0, 0.0]], outcome, time, duration }
    }

    #[test]
    fn ratios_count_only_reached_reproductions() {
        let reps = [
            rep(Outcome::Reached, 2.0, 4.0),
            rep(Outcome::Reached, 10.0, 4.0),
            rep(Outcome::Timeout, 12.0, 4.0),
            rep(Outcome::Reached, 5.0, 2.0),
        ];
        let s = ReachStats::of(&reps, 3.0);
        assert_eq!((s.rollouts, s.reached, s.fair, s.within_duration), (4, 3, 3, 1));
        assert!((s.ratio_mean().unwrap() - (0.5 + 2.5 + 2.5) / 3.0).abs() < 1e-12);
        assert_eq!(s.ratio_max, 2.5);
        assert!(!s.all_fair() && ReachStats::of(&reps[..2], 3.0).all_fair());
        let strict = ReachStats::of(&reps, 2.0);
        assert_eq!(strict.fair, 1, "rho = 2.5 is not within a factor of 2");
    }

    #[test]
    fn merged_means_weigh_every_reproduction() {
        let mut a = ReachStats::of(&[rep(Outcome::Reached, 1.0, 1.0)], 3.0);
        let b = ReachStats::of(&[rep(Outcome::Reached, 2.0, 1.0), rep(Outcome::Reached, 3.0, 1.0)], 3.0);
        a.merge(&b);
        assert_eq!((a.rollouts, a.reached, a.fair), (3, 3, 3));
        assert_eq!(a.ratio_mean(), Some(2.0));
        assert_eq!(a.ratio_max, 3.0);
        assert_eq!(ReachStats::default().ratio_mean(), None);
        assert!(ReachStats::default().all_fair(), "nothing to reach");
    }
}
