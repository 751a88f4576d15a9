//! Golden-section search (Kiefer 1953): the one line search of the pipeline, used by the
//! early-contact check, the workspace refinement of the impact time and the paddle-limit
//! peak search.
//!
//! Written here rather than taken from a crate: it runs inside the planning path, so it must
//! not allocate, must bound its iterations, must pass the objective's error through, and the
//! callers pin which side of the bracket a tie keeps (their outputs are golden-tested to the
//! bit). The search is the textbook one: two interior points at 1/φ of the bracket, one new
//! evaluation per step, the bracket shrinking by 1/φ ≈ 0.618 each step.

/// (√5 − 1) / 2 = 1/φ: the fraction of the bracket kept each step.
pub const INV_PHI: f64 = 0.618_033_988_749_894_8;

/// Which sub-bracket a tie between the two interior values keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ties {
    /// `f(x1) <= f(x2)` keeps [a, x2] (the left one).
    Left,
    /// `f(x1) < f(x2)` keeps [a, x2]; a tie keeps [x1, b] (the right one).
    Right,
}

/// When the search stops: the bracket is at most `tolerance` wide, or after
/// `max_iterations` steps (one evaluation each), whichever comes first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Width of the bracket at which the search stops, in units of the argument.
    pub tolerance: f64,
    /// Bound on the steps after the two first evaluations.
    pub max_iterations: usize,
}

/// The two interior points of the final bracket and their values (`x1 < x2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// The left interior point.
    pub x1: f64,
    /// `f(x1)`.
    pub f1: f64,
    /// The right interior point.
    pub x2: f64,
    /// `f(x2)`.
    pub f2: f64,
}

impl Bracket {
    /// The better of the two interior points, `(x, f(x))`: `x1` only if `f1 < f2`.
    pub fn lower(&self) -> (f64, f64) {
        if self.f1 < self.f2 {
            (self.x1, self.f1)
        } else {
            (self.x2, self.f2)
        }
    }
}

/// Golden-section minimisation of `f` over [a, b] (a < b): evaluates the two interior points
/// (left first), then replaces one per step until the bracket is at most `stop.tolerance`
/// wide or `stop.max_iterations` steps are done. Returns the final interior points; the first
/// error of `f` stops the search and is returned. A NaN value compares false and so keeps
/// the right sub-bracket. Every evaluation is `f`'s: a caller that wants the best of all
/// evaluated points records them in `f`.
pub fn minimize<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    mut a: f64,
    mut b: f64,
    stop: Stop,
    ties: Ties,
) -> Result<Bracket, E> {
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let mut f1 = f(x1)?;
    let mut f2 = f(x2)?;
    for _ in 0..stop.max_iterations {
        if b - a <= stop.tolerance {
            break;
        }
        let keep_left = match ties {
            Ties::Left => f1 <= f2,
            Ties::Right => f1 < f2,
        };
        if keep_left {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            f1 = f(x1)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            f2 = f(x2)?;
        }
    }
    Ok(Bracket { x1, f1, x2, f2 })
}

#[cfg(test)]
mod tests {
    use super::*;

    const STOP: Stop = Stop {
        tolerance: 1e-10,
        max_iterations: 100,
    };

    #[test]
    fn finds_the_minimum_of_a_parabola() {
        // (x − 0.3)² on [0, 1]: the minimum is 0.3; the bracket shrinks to 1e-10.
        let r = minimize(
            |x| Ok::<_, ()>((x - 0.3) * (x - 0.3)),
            0.0,
            1.0,
            STOP,
            Ties::Left,
        )
        .unwrap();
        let (x, v) = r.lower();
        assert!((x - 0.3).abs() < 1e-10, "x = {x}");
        assert!(v < 1e-20);
    }

    #[test]
    fn shrinks_by_the_golden_ratio_and_respects_the_bound() {
        // Each step keeps 1/φ of the bracket: n steps from width 1 leave INV_PHI^(n+1) around
        // the interior points; with 10 steps the points are within 0.618^10 ≈ 8e-3 of 0.3.
        let mut count = 0;
        let stop = Stop {
            tolerance: 0.0,
            max_iterations: 10,
        };
        let r = minimize(
            |x| {
                count += 1;
                Ok::<_, ()>((x - 0.3f64).abs())
            },
            0.0,
            1.0,
            stop,
            Ties::Left,
        )
        .unwrap();
        assert_eq!(count, 12, "two first evaluations and one per step");
        assert!(r.x1 < r.x2);
        assert!((r.x2 - r.x1) < INV_PHI.powi(11) * 1.000_001);
        assert!((r.lower().0 - 0.3).abs() < INV_PHI.powi(10));
    }

    #[test]
    fn ties_choose_the_side() {
        // A constant: every comparison is a tie; Left keeps shrinking towards a, Right
        // towards b.
        let left = minimize(|_| Ok::<_, ()>(1.0), 0.0, 1.0, STOP, Ties::Left).unwrap();
        let right = minimize(|_| Ok::<_, ()>(1.0), 0.0, 1.0, STOP, Ties::Right).unwrap();
        assert!(left.x2 < 1e-9, "{left:?}");
        assert!(right.x1 > 1.0 - 1e-9, "{right:?}");
    }

    #[test]
    fn passes_the_first_error_through() {
        let mut n = 0;
        let r = minimize(
            |x| {
                n += 1;
                if n == 5 { Err(n) } else { Ok(x * x) }
            },
            -1.0,
            1.0,
            STOP,
            Ties::Left,
        );
        assert_eq!(r, Err(5));
    }
}
