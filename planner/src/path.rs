//! Geometric head paths: straight lines and circular arcs joined end to end, parameterised
//! by arc length.
//!
//! A path is a chain of pieces; piece k starts where piece k − 1 ends. With `s` the arc
//! length from the path's start (m), each piece gives the point `p(s)` (m), the unit tangent
//! `p′(s) = dp/ds` and the curvature vector `p″(s) = d²p/ds²` (1/m): zero on a line,
//! `−(p − c)/r²` on an arc of centre c and radius r (pointing at the centre, length 1/r).
//! A time law `s(t)` then gives the head's velocity `p′ ṡ` and acceleration
//! `p′ s̈ + p″ ṡ²`.

use crate::Vec3;
use crate::topp::TimeLaw;

/// One piece of a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// From `from` to `to` (m).
    Line {
        /// Start point (m).
        from: Vec3,
        /// End point (m).
        to: Vec3,
    },
    /// A circular arc of centre `center` and radius `radius_m` in the plane spanned by the
    /// orthonormal `u` and `v`: `p(φ) = c + r (u cos φ + v sin φ)` for φ from `start_rad`
    /// through `sweep_rad` (signed: negative turns from u towards −v).
    Arc {
        /// Centre (m).
        center: Vec3,
        /// Radius (m, > 0).
        radius_m: f64,
        /// In-plane unit vector at φ = 0.
        u: Vec3,
        /// In-plane unit vector at φ = π/2.
        v: Vec3,
        /// Angle at the start (rad).
        start_rad: f64,
        /// Signed angle swept (rad).
        sweep_rad: f64,
    },
}

impl Piece {
    /// Arc length (m).
    pub fn length_m(&self) -> f64 {
        match self {
            Piece::Line { from, to } => (to - from).norm(),
            Piece::Arc {
                radius_m,
                sweep_rad,
                ..
            } => radius_m * sweep_rad.abs(),
        }
    }

    /// Point, unit tangent and curvature vector at arc length `s` from the piece's start
    /// (m; clamped to the piece).
    pub fn at(&self, s: f64) -> (Vec3, Vec3, Vec3) {
        let len = self.length_m();
        let s = s.clamp(0.0, len);
        match *self {
            Piece::Line { from, to } => {
                if len == 0.0 {
                    return (from, Vec3::zeros(), Vec3::zeros());
                }
                let t = (to - from) / len;
                (from + t * s, t, Vec3::zeros())
            }
            Piece::Arc {
                center,
                radius_m,
                u,
                v,
                start_rad,
                sweep_rad,
            } => {
                let dir = sweep_rad.signum();
                let phi = start_rad + dir * s / radius_m;
                let radial = u * phi.cos() + v * phi.sin();
                let tangent = (v * phi.cos() - u * phi.sin()) * dir;
                (center + radial * radius_m, tangent, -radial / radius_m)
            }
        }
    }
}

/// A chain of pieces, parameterised by arc length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeadPath {
    pieces: Vec<Piece>,
    /// Arc length at the start of each piece (m), and the total at the end.
    starts: Vec<f64>,
}

impl HeadPath {
    /// An empty path.
    pub fn new() -> Self {
        Self {
            pieces: Vec::new(),
            starts: vec![0.0],
        }
    }

    /// Append a piece (it should start where the path ends).
    pub fn push(&mut self, piece: Piece) {
        let end = self.length_m() + piece.length_m();
        self.pieces.push(piece);
        self.starts.push(end);
    }

    /// The pieces, in order.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// Total arc length (m).
    pub fn length_m(&self) -> f64 {
        self.starts.last().copied().unwrap_or(0.0)
    }

    /// Arc length at the start of piece `k` (m).
    pub fn piece_start_m(&self, k: usize) -> f64 {
        self.starts
            .get(k)
            .copied()
            .unwrap_or_else(|| self.length_m())
    }

    /// The piece that holds arc length `s` (the later one at a joint) and `s` within it.
    pub fn locate(&self, s: f64) -> Option<(usize, f64)> {
        if self.pieces.is_empty() {
            return None;
        }
        let k = self.starts[1..]
            .partition_point(|&e| e <= s)
            .min(self.pieces.len() - 1);
        Some((k, s - self.starts[k]))
    }

    /// Point, unit tangent and curvature vector at arc length `s` (m, clamped).
    pub fn at(&self, s: f64) -> (Vec3, Vec3, Vec3) {
        match self.locate(s.clamp(0.0, self.length_m())) {
            Some((k, local)) => self.pieces[k].at(local),
            None => (Vec3::zeros(), Vec3::zeros(), Vec3::zeros()),
        }
    }

    /// (point, tangent, curvature) on each side of arc length `s`: two entries where `s`
    /// is a joint between pieces (the curvature jumps there; the tangent does not on a
    /// tangent-continuous path), else one.
    pub fn sides(&self, s: f64) -> Vec<(Vec3, Vec3, Vec3)> {
        let s = s.clamp(0.0, self.length_m());
        let tol = 1e-12 * self.length_m().max(1.0);
        match self.locate(s) {
            Some((k, local)) if k > 0 && local.abs() <= tol => {
                let before = &self.pieces[k - 1];
                vec![before.at(before.length_m()), self.pieces[k].at(0.0)]
            }
            Some((k, local)) => vec![self.pieces[k].at(local)],
            None => vec![(Vec3::zeros(), Vec3::zeros(), Vec3::zeros())],
        }
    }

    /// Point at arc length `s` (m).
    pub fn point(&self, s: f64) -> Vec3 {
        self.at(s).0
    }
}

/// A head path with its time law.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    /// The path.
    pub path: HeadPath,
    /// s(t) along it.
    pub law: TimeLaw,
}

impl TimedPath {
    /// Head position at time `t_s` (s, clamped to the motion).
    pub fn position_at(&self, t_s: f64) -> Vec3 {
        self.path.point(self.law.s_at(t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_u_turn_is_continuous_with_the_right_curvature() {
        let r = 0.01;
        let mut p = HeadPath::new();
        p.push(Piece::Line {
            from: Vec3::new(0.0, -0.5, 0.0),
            to: Vec3::new(0.0, 0.5, 0.0),
        });
        // Turn up and back: centre above the line end, from φ = −π/2 to +π/2 in the y–z
        // plane (u = y, v = z).
        p.push(Piece::Arc {
            center: Vec3::new(0.0, 0.5, r),
            radius_m: r,
            u: Vec3::y(),
            v: Vec3::z(),
            start_rad: -std::f64::consts::FRAC_PI_2,
            sweep_rad: std::f64::consts::PI,
        });
        p.push(Piece::Line {
            from: Vec3::new(0.0, 0.5, 2.0 * r),
            to: Vec3::new(0.0, -0.5, 2.0 * r),
        });
        let total = 2.0 + std::f64::consts::PI * r;
        assert!((p.length_m() - total).abs() < 1e-12);
        let eps = 1e-9;
        for s in [1.0, 1.0 + std::f64::consts::PI * r] {
            let (a, ta, _) = p.at(s - eps);
            let (b, tb, _) = p.at(s + eps);
            assert!((a - b).norm() < 1e-8, "position jump at {s}");
            assert!((ta - tb).norm() < 1e-6, "tangent jump at {s}");
        }
        let (pt, t, k) = p.at(1.0 + 0.5 * std::f64::consts::PI * r);
        assert!((pt - Vec3::new(0.0, 0.5 + r, r)).norm() < 1e-12);
        assert!((t - Vec3::z()).norm() < 1e-12);
        assert!((k.norm() - 1.0 / r).abs() < 1e-9);
        // The tangent is the derivative of the point (central difference, O(h²)).
        let h = 1e-6;
        for s in [0.3, 1.0 + 0.01, 1.7] {
            let d = (p.point(s + h) - p.point(s - h)) / (2.0 * h);
            assert!((d - p.at(s).1).norm() < 1e-6, "s = {s}");
        }
    }
}
