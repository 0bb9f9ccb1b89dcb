//! Time-optimal time laws along a path: TOPP-RA, reachability analysis (Pham & Pham, "A
//! New Approach to Time-Optimal Path Parameterization Based on Reachability Analysis",
//! IEEE T-RO 34(3), 2018).
//!
//! # Problem
//! A path is given by its arc length `s ∈ [0, S]` on a grid `s_0 = 0 < s_1 < … < s_N = S`.
//! The state is `x = ṡ²` (m²/s²) at each grid point and the control `u = s̈` (m/s²),
//! constant on each interval, so `x_{i+1} = x_i + 2 Δs_i u_i` (Δs_i = s_{i+1} − s_i).
//! Every limit at grid point i is linear in (u, x) for joint or Cartesian accelerations
//! (`q̈ = q′ u + q″ x`) and a bound on x for speeds (`|q̇| = |q′| √x`):
//!
//! ```text
//! a_k u + b_k x ≤ c_k   (each row k of point i)        0 ≤ x ≤ x_max,i
//! ```
//!
//! # Algorithm
//! * Backward pass: the controllable sets `K_i = [0, K̄_i]`, the states at i from which the
//!   end state is reachable: `K_N = {x_end}`, and `K̄_i` the largest x ≤ x_max,i with some
//!   admissible u that lands in `K_{i+1}`. The admissible (x, u) of a point form a convex
//!   polygon, so the x that can land in an interval form an interval containing 0 (u = 0
//!   at rest is admissible whenever every c_k ≥ 0): its upper end is found by bisection.
//! * Forward pass: from `x_0 = x_start`, take the largest admissible u that keeps
//!   `x_{i+1} ∈ K_{i+1}`. This greedy choice is time-optimal on the grid (Pham & Pham,
//!   theorem 1).
//! * Time: with u constant on an interval, `Δt_i = 2 Δs_i / (√x_i + √x_{i+1})`.
//!
//! The control u_i of an interval must satisfy the limits at both its ends (the far end's
//! rows at `x_i + 2 Δs_i u_i`: the first-order interpolation scheme of the paper, §V);
//! inside an interval the path's tangent and curvature still turn, so a grid fine against
//! the curvature keeps the remaining error small (callers add a margin to the limits).

/// One limit row `a u + b x ≤ c` at a grid point (u = s̈ in m/s², x = ṡ² in m²/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Coefficient of u (s²/m · unit of c).
    pub a: f64,
    /// Coefficient of x.
    pub b: f64,
    /// Bound (the limited quantity's unit, e.g. rad/s² or m/s²).
    pub c: f64,
}

/// The limits at one grid point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointLimits {
    /// Largest x = ṡ² (m²/s², finite).
    pub x_max: f64,
    /// Linear rows in (u, x).
    pub rows: Vec<Row>,
}

/// Why no time law was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToppError {
    /// The inputs are unusable (grid not increasing, sizes differ, limits not finite).
    #[error("time-optimal law: {0}")]
    Invalid(String),
    /// No admissible motion through grid point `index` (at arc length `s_m`): the limits
    /// there exclude even rest.
    #[error("time-optimal law: no admissible motion at s = {s_m:.4} m (grid point {index})")]
    Infeasible {
        /// Grid point.
        index: usize,
        /// Arc length (m).
        s_m: f64,
    },
}

/// A time law s(t) on a grid: piecewise constant s̈.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeLaw {
    /// Grid arc lengths (m).
    pub s_m: Vec<f64>,
    /// ṡ² at each grid point (m²/s²).
    pub x: Vec<f64>,
    /// s̈ on each interval (m/s²), one fewer than the points.
    pub u: Vec<f64>,
    /// Time at each grid point (s, from 0).
    pub t_s: Vec<f64>,
}

impl TimeLaw {
    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.t_s.last().copied().unwrap_or(0.0)
    }

    /// (s, ṡ, s̈) at time `t_s` (clamped to the law's span).
    pub fn state_at(&self, t_s: f64) -> (f64, f64, f64) {
        let n = self.t_s.len();
        if n < 2 {
            return (self.s_m.first().copied().unwrap_or(0.0), 0.0, 0.0);
        }
        let t = t_s.clamp(0.0, self.duration_s());
        let i = self.t_s[1..].partition_point(|&e| e <= t).min(n - 2);
        let tau = t - self.t_s[i];
        let v0 = self.x[i].max(0.0).sqrt();
        let u = self.u[i];
        let ds = self.s_m[i + 1] - self.s_m[i];
        let s = (self.s_m[i] + v0 * tau + 0.5 * u * tau * tau).min(self.s_m[i] + ds);
        ((s), (v0 + u * tau).max(0.0), u)
    }

    /// Arc length at time `t_s` (m).
    pub fn s_at(&self, t_s: f64) -> f64 {
        self.state_at(t_s).0
    }

    /// Time at which the law reaches arc length `s` (s; the first time, clamped).
    pub fn time_at_s(&self, s: f64) -> f64 {
        let n = self.s_m.len();
        if n < 2 {
            return 0.0;
        }
        let i = self.s_m[1..].partition_point(|&e| e <= s).min(n - 2);
        let d = (s - self.s_m[i]).clamp(0.0, self.s_m[i + 1] - self.s_m[i]);
        let (v0, u) = (self.x[i].max(0.0).sqrt(), self.u[i]);
        // d = v0 τ + u τ²/2  ⇒  τ = 2d / (v0 + sqrt(v0² + 2 u d)) (stable for any u).
        let disc = (v0 * v0 + 2.0 * u * d).max(0.0).sqrt();
        let tau = if v0 + disc > 0.0 {
            2.0 * d / (v0 + disc)
        } else {
            0.0
        };
        self.t_s[i] + tau
    }
}

/// The admissible interval of u on the interval from point `lim` (state `x`) to point
/// `next` over `ds`, or `None` when empty: the rows of both ends, the far end's evaluated
/// at its state `x + 2 ds u` (TOPP-RA's first-order interpolation scheme: the limits hold
/// at both ends of every interval, so a control the near end allows cannot break the far
/// end's limits, as on a turn where a row is momentarily blind to the tangential
/// acceleration).
fn u_range(lim: &PointLimits, next: &PointLimits, ds: f64, x: f64) -> Option<(f64, f64)> {
    if x > lim.x_max * (1.0 + 1e-12) {
        return None;
    }
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let near = lim.rows.iter().map(|r| (r.a, r.c - r.b * x, r.c));
    let far = next
        .rows
        .iter()
        .map(|r| (r.a + 2.0 * ds * r.b, r.c - r.b * x, r.c));
    for (a, rhs, c) in near.chain(far) {
        if a > 0.0 {
            hi = hi.min(rhs / a);
        } else if a < 0.0 {
            lo = lo.max(rhs / a);
        } else if rhs < -1e-12 * c.abs().max(1e-300) {
            return None;
        }
    }
    // At the top of a controllable set the interval closes to a point; round-off may
    // cross its ends by a few ulps.
    let slack = 1e-9 * (lo.abs() + hi.abs()).max(1e-300);
    if lo <= hi {
        Some((lo, hi))
    } else if lo - hi <= slack {
        let mid = 0.5 * (lo + hi);
        Some((mid, mid))
    } else {
        None
    }
}

/// Can state x at a point with limits `lim` reach [0, k_next] at `next` over `ds`?
fn can_land(lim: &PointLimits, next: &PointLimits, x: f64, ds: f64, k_next: f64) -> bool {
    u_range(lim, next, ds, x).is_some_and(|(lo, hi)| {
        x + 2.0 * ds * lo <= k_next * (1.0 + 1e-12) && x + 2.0 * ds * hi >= 0.0
    })
}

fn check_inputs(s: &[f64], limits: &[PointLimits]) -> Result<(), ToppError> {
    if s.len() < 2 || s.len() != limits.len() {
        return Err(ToppError::Invalid(format!(
            "{} grid points and {} limits (need >= 2, equal)",
            s.len(),
            limits.len()
        )));
    }
    if !s.windows(2).all(|w| w[1] > w[0]) || !s.iter().all(|v| v.is_finite()) {
        return Err(ToppError::Invalid(
            "grid must be finite and increasing".into(),
        ));
    }
    let finite_rows = |l: &PointLimits| {
        l.rows
            .iter()
            .all(|r| r.a.is_finite() && r.b.is_finite() && r.c.is_finite())
    };
    if let Some(i) = limits
        .iter()
        .position(|l| !(l.x_max.is_finite() && l.x_max >= 0.0 && finite_rows(l)))
    {
        return Err(ToppError::Invalid(format!(
            "limits at grid point {i} are not finite"
        )));
    }
    Ok(())
}

/// The upper ends K̄_i of the controllable sets (backward pass).
fn controllable(s: &[f64], limits: &[PointLimits], x_end: f64) -> Result<Vec<f64>, ToppError> {
    let n = s.len();
    let mut k = vec![0.0; n];
    k[n - 1] = x_end.min(limits[n - 1].x_max);
    for i in (0..n - 1).rev() {
        let ds = s[i + 1] - s[i];
        let (lim, next) = (&limits[i], &limits[i + 1]);
        let top = lim.x_max;
        k[i] = if can_land(lim, next, top, ds, k[i + 1]) {
            top
        } else if !can_land(lim, next, 0.0, ds, k[i + 1]) {
            return Err(ToppError::Infeasible {
                index: i,
                s_m: s[i],
            });
        } else {
            let (mut lo, mut hi) = (0.0, top);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if can_land(lim, next, mid, ds, k[i + 1]) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
    }
    Ok(k)
}

/// The time-optimal law on grid `s` (m) under `limits` (one per grid point), from ṡ² =
/// `x_start` to ṡ² = `x_end` (m²/s²; 0 for rest to rest).
pub fn time_optimal(
    s: &[f64],
    limits: &[PointLimits],
    x_start: f64,
    x_end: f64,
) -> Result<TimeLaw, ToppError> {
    check_inputs(s, limits)?;
    let n = s.len();
    let k = controllable(s, limits, x_end)?;
    if x_start > k[0] * (1.0 + 1e-12) {
        return Err(ToppError::Infeasible {
            index: 0,
            s_m: s[0],
        });
    }
    let mut x = vec![0.0; n];
    let mut u = vec![0.0; n - 1];
    let mut t = vec![0.0; n];
    x[0] = x_start.min(k[0]);
    for i in 0..n - 1 {
        let ds = s[i + 1] - s[i];
        let (lo, hi) =
            u_range(&limits[i], &limits[i + 1], ds, x[i]).ok_or(ToppError::Infeasible {
                index: i,
                s_m: s[i],
            })?;
        // Stay inside the next controllable set, also against round-off.
        let next = (x[i] + 2.0 * ds * hi).min(k[i + 1]);
        let next = next.max(x[i] + 2.0 * ds * lo).clamp(0.0, k[i + 1]);
        u[i] = (next - x[i]) / (2.0 * ds);
        x[i + 1] = next;
        let speeds = x[i].sqrt() + next.sqrt();
        if speeds <= 0.0 {
            return Err(ToppError::Infeasible {
                index: i,
                s_m: s[i],
            });
        }
        t[i + 1] = t[i] + 2.0 * ds / speeds;
    }
    Ok(TimeLaw {
        s_m: s.to_vec(),
        x,
        u,
        t_s: t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line under |s̈| ≤ a and ṡ ≤ v: the trapezoid, T = L/v + v/a (Corke §3.3.1).
    fn line(len: f64, v: f64, a: f64, n: usize) -> TimeLaw {
        let s: Vec<f64> = (0..=n).map(|i| len * i as f64 / n as f64).collect();
        let lim = PointLimits {
            x_max: v * v,
            rows: vec![
                Row {
                    a: 1.0,
                    b: 0.0,
                    c: a,
                },
                Row {
                    a: -1.0,
                    b: 0.0,
                    c: a,
                },
            ],
        };
        time_optimal(&s, &vec![lim; n + 1], 0.0, 0.0).unwrap()
    }

    #[test]
    fn a_line_gets_the_trapezoid() {
        let (len, v, a) = (0.6, 0.13, 0.4);
        let law = line(len, v, a, 600);
        let want = len / v + v / a;
        // Exact for constant limits: the switch points fall between grid points, which
        // costs at most one interval's time at each switch.
        let dt = len / 600.0 / v;
        assert!(
            (law.duration_s() - want).abs() < 2.0 * dt,
            "{} vs {want}",
            law.duration_s()
        );
        // Triangle when the line is too short for cruise: T = 2 sqrt(L/a).
        let law = line(0.01, v, a, 400);
        let want = 2.0 * (0.01f64 / a).sqrt();
        assert!(
            (law.duration_s() - want).abs() < 1e-3 * want,
            "{}",
            law.duration_s()
        );
        // The state at a time is consistent with the time at a state.
        let law = line(len, v, a, 600);
        for t in [0.1, 1.0, 3.0, law.duration_s() - 0.05] {
            let (s, sd, _) = law.state_at(t);
            assert!((law.time_at_s(s) - t).abs() < 1e-9, "t = {t}");
            assert!(sd <= v * (1.0 + 1e-9));
        }
    }

    #[test]
    fn infeasible_limits_are_reported_with_their_place() {
        let s = [0.0, 0.5, 1.0];
        let ok = PointLimits {
            x_max: 1.0,
            rows: vec![
                Row {
                    a: 1.0,
                    b: 0.0,
                    c: 1.0,
                },
                Row {
                    a: -1.0,
                    b: 0.0,
                    c: 1.0,
                },
            ],
        };
        // A point that forbids rest (s̈ ≥ 1 and s̈ ≤ −1 at once).
        let bad = PointLimits {
            x_max: 1.0,
            rows: vec![
                Row {
                    a: -1.0,
                    b: 0.0,
                    c: -1.0,
                },
                Row {
                    a: 1.0,
                    b: 0.0,
                    c: -1.0,
                },
            ],
        };
        let e = time_optimal(&s, &[ok.clone(), bad, ok], 0.0, 0.0).unwrap_err();
        assert_eq!(e, ToppError::Infeasible { index: 1, s_m: 0.5 });
        assert!(matches!(
            time_optimal(
                &[0.0, 0.0],
                &[PointLimits::default(), PointLimits::default()],
                0.0,
                0.0
            ),
            Err(ToppError::Invalid(_))
        ));
    }
}
