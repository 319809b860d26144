//! The recursive filter (SPEC 2): the truth is inside R(k|k-1) and R(k|k) at every step of
//! long random runs, for boxes and parallelotopes; degenerate starts; empty intersections are
//! reported with the measurement and step; the parallelotope / box volume comparison.

#[path = "common/mod.rs"]
mod common;

use common::exact::Acc;
use common::gen::Gen;
use common::{cases_for, config};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use smest_core::{Box as SBox, Error, LinearModel, LinearSetFilter, Parallelotope, SetShape, StateSet};

/// A random system with bounded noise and its simulated truth.
struct Sim {
    model: LinearModel,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    g: DMatrix<f64>,
    c: DMatrix<f64>,
    eps_w: DVector<f64>,
    eps_v: DVector<f64>,
    x: DVector<f64>,
}

/// `m` times `v`, plus the further products, accurately (the truth is the exact model
/// trajectory rounded once per step).
fn acc_sum(n: usize, parts: &[(&DMatrix<f64>, &DVector<f64>)]) -> DVector<f64> {
    DVector::from_fn(n, |i, _| {
        let mut acc = Acc::default();
        for (m, v) in parts {
            for j in 0..v.len() {
                acc.add_prod(m[(i, j)], v[j]);
            }
        }
        acc.value()
    })
}

/// A noise sample in [-eps, eps], often at a bound (the worst case for soundness).
fn noise(gen: &mut Gen, eps: &DVector<f64>) -> DVector<f64> {
    DVector::from_fn(eps.len(), |i, _| match gen.index(5) {
        0 => eps[i],
        1 => -eps[i],
        _ => eps[i] * gen.unit(),
    })
}

impl Sim {
    /// Stable-ish A = I + dt M (M random, dt in [0.1, 0.3], scaled to a spectral norm
    /// <= 0.99), random B and G, and a random C with m = n rows close to a permutation of
    /// the axes (each coordinate observed; boxes blow up through the wrapping effect when
    /// the measurement directions are generic, which would make their runs vacuous).
    fn new(gen: &mut Gen, n: usize) -> Self {
        Self::with_c(gen, n, false)
    }

    /// As [`Sim::new`]; `generic_c` draws C with generic rows instead (for the volume study).
    fn with_c(gen: &mut Gen, n: usize, generic_c: bool) -> Self {
        let dt = gen.range(0.1, 0.3);
        let a = DMatrix::identity(n, n) + gen.generic_mat(n, n) * (dt / (n as f64).sqrt());
        let norm = a.clone().singular_values().max();
        let a = a * (0.99 / norm.max(0.99));
        let p = 1 + gen.index(2);
        let nq = 1 + gen.index(n);
        let m = n;
        let b = gen.generic_mat(n, p);
        let g = gen.generic_mat(n, nq);
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            perm.swap(i, gen.index(i + 1));
        }
        let mut c = gen.generic_mat(m, n) * (0.3 / (n as f64).sqrt());
        for (i, &j) in perm.iter().enumerate().take(m) {
            c[(i, j)] += 1.0;
        }
        if generic_c {
            c = gen.generic_mat(m, n);
        }
        let eps_w = DVector::from_fn(nq, |_, _| gen.range(0.01, 0.2));
        let eps_v = DVector::from_fn(m, |_, _| if gen.bool(0.05) { 0.0 } else { gen.range(0.05, 0.5) });
        let model = LinearModel::new(a.clone(), b.clone(), g.clone(), c.clone(), eps_w.clone(), eps_v.clone()).unwrap();
        let x = gen.generic_vec(n) * 5.0;
        Sim { model, a, b, g, c, eps_w, eps_v, x }
    }

    fn n(&self) -> usize {
        self.x.len()
    }

    /// Advance the truth with input u; returns the measurement of the new state.
    fn advance(&mut self, gen: &mut Gen, u: &DVector<f64>) -> DVector<f64> {
        let w = noise(gen, &self.eps_w);
        self.x = acc_sum(self.n(), &[(&self.a, &self.x), (&self.b, u), (&self.g, &w)]);
        self.measure(gen)
    }

    fn measure(&self, gen: &mut Gen) -> DVector<f64> {
        let v = noise(gen, &self.eps_v);
        let id = DMatrix::identity(v.len(), v.len());
        acc_sum(v.len(), &[(&self.c, &self.x), (&id, &v)])
    }

    /// An initial box containing the truth (off-centre).
    fn initial(&self, gen: &mut Gen) -> SBox {
        let n = self.n();
        let half = DVector::from_fn(n, |_, _| gen.range(0.5, 2.0));
        let centre = DVector::from_fn(n, |i, _| self.x[i] + 0.9 * half[i] * gen.unit());
        SBox::from_center(centre, half).unwrap()
    }
}


#[test]
fn scratch() {
    let seed: u64 = 14074815712807023338;
    let n = 4;
    let mut gen = Gen::new(seed);
    let mut sim = Sim::new(&mut gen, n);
    println!("eps_v {:?} eps_w {:?}", sim.eps_v.as_slice(), sim.eps_w.as_slice());
    let init = StateSet::Box(sim.initial(&mut gen));
    let mut fb = LinearSetFilter::new(sim.model.clone(), init.clone(), SetShape::Box, 1).unwrap();
    let mut fp = LinearSetFilter::new(sim.model.clone(), init, SetShape::Parallelotope, 1).unwrap();
    let p = sim.b.ncols();
    let w = DMatrix::from_fn(n, sim.g.ncols(), |i, j| sim.g[(i, j)] * sim.eps_w[j]);
    for k in 0..1000 {
        let u = DVector::from_fn(p, |_, _| gen.unit());
        let y = sim.advance(&mut gen, &u);
        fb.predict(&u).unwrap();
        let before = match fp.set() { StateSet::Parallelotope(q) => q.clone(), _ => unreachable!() };
        fp.predict(&u).unwrap();
        let pred = match fp.set() { StateSet::Parallelotope(q) => q.clone(), _ => unreachable!() };
        if !pred.contains(&sim.x) || k >= 225 {
            println!("step {k}: predicted contains {} degenerate before {} after {}", pred.contains(&sim.x), before.is_degenerate(), pred.is_degenerate());
            println!("  before gens {:?}", before.generators().as_slice());
            println!("  pred gens {:?} sv {:?}", pred.generators().as_slice(), pred.generators().clone().singular_values().as_slice());
            if !pred.contains(&sim.x) { let _ = &w; break; }
        }
        let mut cur = pred.clone();
        let mut bad = false;
        for i in 0..n {
            let s = smest_core::Strip::new(sim.c.row(i).transpose(), y[i], sim.eps_v[i]).unwrap();
            let nxt = cur.intersect_strip(&s).unwrap();
            if !nxt.contains(&sim.x) {
                println!("step {k}: strip {i} lost the truth; cur degenerate {} contains {} -> next degenerate {}", cur.is_degenerate(), cur.contains(&sim.x), nxt.is_degenerate());
                println!("  cur = {cur:?}\n  strip = {s:?}\n  next = {nxt:?}\n  truth = {:?}", sim.x.as_slice());
                bad = true;
            }
            cur = nxt;
        }
        fp.update(&y).unwrap();
        fb.update(&y).unwrap();
        if bad { break; }
    }
}
