//! Theorem 6.1: guaranteed bounds on the time to contact tau = 2 A / A_dot over a box of states.
//!
//! The state is xi = [Q; Q_dot] (p shape components and their rates), A(Q) = Q' K Q and
//! A_dot = Q' J Q_dot with J = K + K' ((6.20)-(6.21)), K with a zero diagonal (so both are
//! multilinear: affine in each coordinate). On a box B, a ratio of two multilinear functions
//! whose denominator does not vanish is monotone in each coordinate, so its extremes over B are
//! attained at vertices of B (for B = B{P(k|k)}, Lemma 6.1).
//!
//! Only the coordinates tau depends on are enumerated (a zero row of J: e.g. the translations,
//! which never enter the area), 2^r vertices (r = 8 for both the 12- and the 8-state layouts of
//! the affine shape space), in Gray-code order: each vertex differs from the previous one in one
//! coordinate, and A, A_dot and the auxiliary vectors J Q, J Q_dot are updated in O(p).
//!
//! Outcomes (all bounds rounded outward, see [`crate::rounding`]):
//! - A_dot has one strict sign on B: tau in [min, max] over the vertices (Theorem 6.1).
//! - A_dot can vanish on B (its range over the vertices contains 0) and A > 0 on B: then
//!   1 / tau = A_dot / (2 A) is a ratio with a non-vanishing denominator, its maximum r_max is at
//!   a vertex, and the guarantee reads "the contour is not approaching (A_dot <= 0) or
//!   tau >= 1 / r_max": `min` = 1 / r_max (+inf if r_max <= 0), `max` = +inf.
//! - A_dot and A can both vanish on B: nothing can be said, `min` = -inf, `max` = +inf.

use nalgebra::DMatrix;

use crate::rounding::{gamma, UNIT_ROUNDOFF};
use crate::MAX_VERTEX_DIM;
use crate::{Error, IntervalBox, Result};

/// Incremental updates between two direct evaluations (bounds the error growth).
const REFRESH: usize = 16;

/// Guaranteed bounds on the time to contact over a set of states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TauBounds {
    /// Lower bound (see the module doc for the infinite cases).
    pub min: f64,
    /// tau at the center of the box (the nominal estimate; +-inf when A_dot = 0 there).
    pub nominal: f64,
    /// Upper bound (+inf when A_dot can vanish).
    pub max: f64,
    /// Whether the area rate can vanish on the box.
    pub rate_can_vanish: bool,
    /// Number of vertices evaluated (2^r).
    pub vertices: usize,
}

/// Enclosures over a box of the relative area rate rho = A_dot / (2 A) and of the area A.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBounds {
    /// [rho_lo, rho_hi].
    pub rate: (f64, f64),
    /// [A_lo, A_hi], A_lo > 0.
    pub area: (f64, f64),
}

/// Precomputed data of Theorem 6.1 for one area form K, with the scratch space of the vertex
/// enumeration (no allocation per evaluation).
#[derive(Debug, Clone, PartialEq)]
pub struct TauEvaluator {
    p: usize,
    /// K and J = K + K', row-major.
    kf: Vec<f64>,
    jf: Vec<f64>,
    relevant: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    uq: Vec<f64>,
    ud: Vec<f64>,
    at_lower: Vec<bool>,
    values: Vec<(f64, f64)>,
}

impl TauEvaluator {
    /// For the area form `k` (p x p, finite, zero diagonal). The state box must then have
    /// dimension 2p. Errors: not square, non-finite, a nonzero diagonal (A not multilinear),
    /// more than 16 relevant coordinates.
    pub fn new(k: &DMatrix<f64>) -> Result<Self> {
        let p = k.nrows();
        if p == 0 || k.ncols() != p {
            return Err(Error::Dimension {
                what: "area form K",
                expected: "a non-empty square matrix".into(),
                got: format!("{}x{}", k.nrows(), k.ncols()),
            });
        }
        if k.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "area form K",
            });
        }
        if (0..p).any(|i| k[(i, i)] != 0.0) {
            return Err(Error::Invalid(
                "area form K must have a zero diagonal (A multilinear, Theorem 6.1)".into(),
            ));
        }
        let j = k + k.transpose();
        let active: Vec<usize> = (0..p)
            .filter(|&i| (0..p).any(|l| j[(i, l)] != 0.0))
            .collect();
        let relevant: Vec<usize> = active
            .iter()
            .cloned()
            .chain(active.iter().map(|i| i + p))
            .collect();
        if relevant.len() > MAX_VERTEX_DIM {
            return Err(Error::Invalid(format!(
                "Theorem 6.1 enumerates 2^r vertices; r = {} exceeds {MAX_VERTEX_DIM}",
                relevant.len()
            )));
        }
        let count = 1usize << relevant.len();
        Ok(TauEvaluator {
            p,
            kf: k.transpose().as_slice().to_vec(),
            jf: j.transpose().as_slice().to_vec(),
            at_lower: vec![true; relevant.len()],
            relevant,
            q: vec![0.0; p],
            qd: vec![0.0; p],
            uq: vec![0.0; p],
            ud: vec![0.0; p],
            values: vec![(0.0, 0.0); count],
        })
    }

    /// State dimension 2p this evaluator expects.
    pub fn state_dim(&self) -> usize {
        2 * self.p
    }

    /// Theorem 6.1 on the box B(center, half) (validated: dimension 2p, finite, half >= 0).
    pub fn bounds_of_box(&mut self, b: &IntervalBox) -> Result<TauBounds> {
        if b.dim() != 2 * self.p {
            return Err(Error::Dimension {
                what: "state box",
                expected: format!("dimension {}", 2 * self.p),
                got: format!("dimension {}", b.dim()),
            });
        }
        Ok(self.bounds_unchecked(b.center().as_slice(), b.half_widths().as_slice()))
    }

    /// a' M b for a p x p matrix stored row-major in `m`.
    fn form(p: usize, a: &[f64], b: &[f64], m: &[f64]) -> f64 {
        let mut s = 0.0;
        for (ai, row) in a.iter().zip(m.chunks_exact(p)) {
            let r: f64 = row.iter().zip(b).map(|(x, y)| x * y).sum();
            s += ai * r;
        }
        s
    }

    /// Direct evaluation at the current vertex: J q, J q_dot, A and A_dot.
    fn refresh(&mut self) -> (f64, f64) {
        let p = self.p;
        for (i, row) in self.jf.chunks_exact(p).enumerate() {
            self.uq[i] = row.iter().zip(&self.q).map(|(x, y)| x * y).sum();
            self.ud[i] = row.iter().zip(&self.qd).map(|(x, y)| x * y).sum();
        }
        let a = Self::form(p, &self.q, &self.q, &self.kf);
        let d = self.q.iter().zip(&self.ud).map(|(x, y)| x * y).sum();
        (a, d)
    }

    /// Theorem 6.1 on the box B(c, h) given by its center and half-widths (length 2p, finite,
    /// h >= 0).
    pub fn bounds(&mut self, c: &[f64], h: &[f64]) -> Result<TauBounds> {
        crate::check::length(c.len(), 2 * self.p, "box center")?;
        crate::check::length(h.len(), 2 * self.p, "box half-widths")?;
        if c.iter().chain(h).any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "box" });
        }
        if h.iter().any(|v| *v < 0.0) {
            return Err(Error::Negative {
                what: "box half-widths",
            });
        }
        Ok(self.bounds_unchecked(c, h))
    }

    /// The vertex walk: A and A_dot at the 2^r vertices of B(c, h) into `self.values`, and the
    /// a-priori error bounds (ea, ed) of each computed value. `None` when the magnitudes are
    /// beyond double precision.
    fn walk(&mut self, c: &[f64], h: &[f64]) -> Option<(f64, f64, usize)> {
        let p = self.p;
        // Magnitudes for the a-priori error bound.
        let mag = |i: usize| c[i].abs() + h[i];
        let (mut ma, mut md) = (0.0, 0.0);
        for i in 0..p {
            for l in 0..p {
                ma += self.kf[i * p + l].abs() * mag(i) * mag(l);
                md += self.jf[i * p + l].abs() * mag(i) * mag(p + l);
            }
        }
        let r = self.relevant.len();
        let n_flips = (1usize << r) - 1;
        // Each value is at most REFRESH incremental updates away from a direct evaluation.
        let nf = n_flips.min(REFRESH) as f64;
        let growth = 1.0 + 4.0 * nf + 4.0 * nf * (nf + 1.0);
        let g = gamma(2 * REFRESH + 4 * p + 8) * growth;
        let (ea, ed) = (g * ma, g * md);
        if !(ea.is_finite() && ed.is_finite()) {
            return None;
        }

        // Gray-code walk over the relevant coordinates, starting at their lower ends.
        self.q.copy_from_slice(&c[..p]);
        self.qd.copy_from_slice(&c[p..]);
        for (t, &i) in self.relevant.iter().enumerate() {
            self.at_lower[t] = true;
            if i < p {
                self.q[i] = c[i] - h[i];
            } else {
                self.qd[i - p] = c[i] - h[i];
            }
        }
        let (mut a, mut d) = self.refresh();
        self.values[0] = (a, d);
        for step in 1..=n_flips {
            let t = step.trailing_zeros() as usize;
            let i = self.relevant[t];
            let lower = self.at_lower[t];
            let delta = if lower { 2.0 * h[i] } else { -2.0 * h[i] };
            let target = if lower { c[i] + h[i] } else { c[i] - h[i] };
            self.at_lower[t] = !lower;
            if i < p {
                self.q[i] = target;
            } else {
                self.qd[i - p] = target;
            }
            if step % REFRESH == 0 {
                (a, d) = self.refresh();
            } else if i < p {
                a += delta * self.uq[i];
                d += delta * self.ud[i];
                let col = &self.jf[i * p..(i + 1) * p]; // J symmetric: column i = row i
                for (u, jv) in self.uq.iter_mut().zip(col) {
                    *u += delta * jv;
                }
            } else {
                let i = i - p;
                d += delta * self.uq[i];
                let col = &self.jf[i * p..(i + 1) * p];
                for (u, jv) in self.ud.iter_mut().zip(col) {
                    *u += delta * jv;
                }
            }
            self.values[step] = (a, d);
        }
        Some((ea, ed, n_flips))
    }

    /// Guaranteed bounds on the relative area rate rho = A_dot / (2 A) (= 1 / tau) over the box
    /// B(c, h) (a validated box of dimension 2p): `Some(((rho_lo, rho_hi), (a_lo, a_hi)))` when
    /// A > 0 on B (then rho is a ratio of multilinear functions with a non-vanishing
    /// denominator, so its extremes are at vertices, as in Theorem 6.1; A is multilinear, its
    /// extremes are at vertices too; all rounded outward), `None` when A can vanish on B.
    pub fn rate_bounds(&mut self, c: &[f64], h: &[f64]) -> Option<RateBounds> {
        let (ea, ed, n_flips) = self.walk(c, h)?;
        let vals = &self.values[..=n_flips];
        let a_lo = vals.iter().map(|v| v.0).fold(f64::INFINITY, f64::min);
        let a_hi = vals.iter().map(|v| v.0).fold(f64::NEG_INFINITY, f64::max);
        let margin = a_lo - ea;
        if margin.is_nan() || margin <= 0.0 {
            return None;
        }
        // |D/2A - d/2a| <= (ed + |d/2a| 2 ea) / (2 (a - ea)) at each vertex.
        let (mut lo, mut hi, mut r_abs) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for &(a, d) in vals {
            let r = d / (2.0 * a);
            lo = lo.min(r);
            hi = hi.max(r);
            r_abs = r_abs.max(r.abs());
        }
        let slack = quotient_up(up(ed + up(2.0 * r_abs * ea)), 2.0 * (a_lo - ea));
        Some(RateBounds {
            rate: (down(down(lo) - slack), up(up(hi) + slack)),
            area: (down(a_lo - ea), up(a_hi + ea)),
        })
    }

    /// J = K + K' (p x p, row-major; symmetric) of the area rate A_dot = Q' J Q_dot.
    pub fn rate_form(&self) -> &[f64] {
        &self.jf
    }

    /// K (p x p, row-major) of the area A = Q' K Q.
    pub fn area_form(&self) -> &[f64] {
        &self.kf
    }

    /// [`Self::bounds`] on a validated box (an `IntervalBox`'s own center and half-widths).
    pub(crate) fn bounds_unchecked(&mut self, c: &[f64], h: &[f64]) -> TauBounds {
        let p = self.p;
        // Nominal: tau at the center.
        let a_c = Self::form(p, &c[..p], &c[..p], &self.kf);
        let d_c = Self::form(p, &c[..p], &c[p..], &self.jf);
        let nominal = 2.0 * a_c / d_c;
        let nominal = if nominal.is_nan() {
            f64::INFINITY
        } else {
            nominal
        };
        let Some((ea, ed, n_flips)) = self.walk(c, h) else {
            // Magnitudes beyond double precision: nothing reliable can be said.
            return TauBounds {
                min: f64::NEG_INFINITY,
                nominal,
                max: f64::INFINITY,
                rate_can_vanish: true,
                vertices: 0,
            };
        };
        let vals = &self.values[..=n_flips];

        let (mut d_lo, mut d_hi, mut a_lo) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
        let mut d_abs = f64::INFINITY;
        for &(a, d) in vals {
            d_lo = d_lo.min(d);
            d_hi = d_hi.max(d);
            a_lo = a_lo.min(a);
            d_abs = d_abs.min(d.abs());
        }
        let vertices = n_flips + 1;
        if d_lo - ed > 0.0 || d_hi + ed < 0.0 {
            // Theorem 6.1. At a vertex with computed (a, d) and exact (A, D), |A - a| <= ea,
            // |D - d| <= ed: |2A/D - 2a/d| <= (2 ea + |2a/d| ed) / (|d| - ed) <= slack.
            let (mut lo, mut hi, mut t_abs) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
            for &(a, d) in vals {
                let t = 2.0 * a / d;
                lo = lo.min(t);
                hi = hi.max(t);
                t_abs = t_abs.max(t.abs());
            }
            let slack = quotient_up(up(2.0 * ea + up(t_abs * ed)), d_abs - ed);
            return TauBounds {
                min: down(down(lo) - slack),
                nominal,
                max: up(up(hi) + slack),
                rate_can_vanish: false,
                vertices,
            };
        }
        if a_lo - ea > 0.0 {
            // 1 / tau = D / (2 A), A > 0 on B: its maximum is at a vertex;
            // |D/2A - d/2a| <= (ed + |d/2a| 2 ea) / (2 (a - ea)).
            let (mut r_max, mut r_abs) = (f64::NEG_INFINITY, 0.0f64);
            for &(a, d) in vals {
                let r = d / (2.0 * a);
                r_max = r_max.max(r);
                r_abs = r_abs.max(r.abs());
            }
            let slack = quotient_up(up(ed + up(2.0 * r_abs * ea)), 2.0 * (a_lo - ea));
            let r_max = up(up(r_max) + slack);
            let min = if r_max > 0.0 {
                down(1.0 / r_max)
            } else {
                f64::INFINITY
            };
            return TauBounds {
                min,
                nominal,
                max: f64::INFINITY,
                rate_can_vanish: true,
                vertices,
            };
        }
        TauBounds {
            min: f64::NEG_INFINITY,
            nominal,
            max: f64::INFINITY,
            rate_can_vanish: true,
            vertices,
        }
    }
}

/// One rounding step down (a quotient's own rounding error is below u |x|).
fn down(x: f64) -> f64 {
    if x.is_finite() {
        x - 2.0 * UNIT_ROUNDOFF * x.abs() - f64::MIN_POSITIVE
    } else {
        x
    }
}

/// An upper bound of `num / den` for `num >= 0` and the computed denominator `den` (the one
/// rounding of the subtraction that produced it, and of the quotient, rounded outward); `+inf`
/// when `den` is not provably positive. The slacks of the vertex errors go through it, so that
/// they are upper bounds too, not only their inputs.
fn quotient_up(num: f64, den: f64) -> f64 {
    let den = down(den);
    if den > 0.0 {
        up(num / den)
    } else {
        f64::INFINITY
    }
}

/// One rounding step up.
fn up(x: f64) -> f64 {
    if x.is_finite() {
        x + 2.0 * UNIT_ROUNDOFF * x.abs() + f64::MIN_POSITIVE
    } else {
        x
    }
}

/// Theorem 6.1 on the box `b` (dimension 2p) for the area form `k` (p x p): see the module doc.
/// Allocates an evaluator; trackers keep one ([`TauEvaluator`]).
pub fn tau_bounds(b: &IntervalBox, k: &DMatrix<f64>) -> Result<TauBounds> {
    TauEvaluator::new(k)?.bounds_of_box(b)
}
