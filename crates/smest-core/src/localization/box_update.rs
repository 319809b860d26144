//! Box update B{B ∩ C} (Lemma 3.2 / Theorem 3.2): exact, from the candidate points E1-E4.

use nalgebra::{Matrix2, Vector2};

use super::extent::{candidates, Quad};
use super::ring::Ring;
use crate::rounding::UNIT_ROUNDOFF;
use crate::{Box2, Result};

/// Theorem 3.2: the minimum box containing `B ∩ C` — the bounding box of the candidates E1
/// (vertices of B in C), E2 (edges of B against both boundary arcs), E3 (landmarks in B) and
/// E4 (arc points with a horizontal or vertical tangent inside B). Exact up to outward
/// rounding, never larger than `b`. [`crate::Error::Empty`] when B ∩ C is empty.
/// Cost O(1): no allocation, 8 square roots, no trigonometry (the ring is precomputed).
pub fn box_ring_update(b: &Box2, ring: &Ring) -> Result<Box2> {
    if ring.is_full() {
        return Ok(b.clone());
    }
    let half = b.half_widths();
    let quad = Quad {
        c: *b.center(),
        t: Matrix2::from_diagonal(half),
    };
    let inv = if half.x > 0.0 && half.y > 0.0 {
        Some(Matrix2::from_diagonal(&Vector2::new(
            1.0 / half.x,
            1.0 / half.y,
        )))
    } else {
        None
    };
    let dirs = [Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0)];
    let cand = candidates(&quad, &inv, ring, &dirs);
    let (x0, x1) = cand.range(0)?;
    let (y0, y1) = cand.range(1)?;
    clip_to_box(b, Vector2::new(x0, y0), Vector2::new(x1, y1))
}

/// `[lo, hi] ∩ b` (b's corners rounded outward), as a box.
pub(crate) fn clip_to_box(b: &Box2, lo: Vector2<f64>, hi: Vector2<f64>) -> Result<Box2> {
    let c = b.center();
    let h = b.half_widths();
    let mut l = Vector2::zeros();
    let mut u = Vector2::zeros();
    for i in 0..2 {
        let slack = 2.0 * UNIT_ROUNDOFF * (c[i].abs() + h[i]);
        let bl = c[i] - h[i] - slack;
        let bu = c[i] + h[i] + slack;
        l[i] = lo[i].max(bl);
        u[i] = hi[i].min(bu);
        if l[i] > u[i] {
            // Only rounding can cause this (candidates are members of B up to tolerance).
            let m = 0.5 * (l[i] + u[i]);
            l[i] = m.clamp(bl, bu);
            u[i] = l[i];
        }
    }
    // Center and half-widths of [l, u], rounded outward (as `IntervalBox::new`); an axis that was not
    // tightened keeps b's own interval (never larger than b).
    let mut oc = Vector2::zeros();
    let mut oh = Vector2::zeros();
    for i in 0..2 {
        let ci = 0.5 * l[i] + 0.5 * u[i];
        let need = (u[i] - ci).max(ci - l[i]);
        let hi = need + UNIT_ROUNDOFF * (ci.abs() + need);
        if hi >= h[i] {
            oc[i] = c[i];
            oh[i] = h[i];
        } else {
            oc[i] = ci;
            oh[i] = hi;
        }
    }
    if oc.iter().chain(oh.iter()).all(|v| v.is_finite()) {
        Ok(Box2::from_parts(oc, oh))
    } else {
        Err(crate::Error::Overflow {
            what: "box ring update",
        })
    }
}
