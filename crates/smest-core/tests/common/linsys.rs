//! Random linear systems for the zonotope-filter tests: stable and marginally stable A,
//! a simulated truth with noise often at its bounds, and the exact interval hull of the
//! feasible set by LP over the whole history (the tightness oracle).

use nalgebra::{DMatrix, DVector};
use smest_core::lp::DenseLp;
use smest_core::LinearModel;

use super::exact::Acc;
use super::gen::Gen;
use super::oracle::{push_bound, push_interval};

/// A system, its initial box and a simulated run (truth and data).
pub struct Run {
    pub model: LinearModel,
    pub c0: DVector<f64>,
    pub h0: DVector<f64>,
    /// Row k: the input of step k (K x p).
    pub inputs: DMatrix<f64>,
    /// Row k: the measurement of x(k+1) (K x m).
    pub outputs: DMatrix<f64>,
    /// truth[k] = x(k); truth[0] is in the initial box.
    pub truth: Vec<DVector<f64>>,
}

/// A noise sample in [-eps, eps], often at a bound (the worst case for soundness).
pub fn noise(gen: &mut Gen, eps: &DVector<f64>) -> DVector<f64> {
    noise_at_bounds(gen, eps, 5)
}

/// A noise sample in [-eps, eps]: each entry at +eps_i or -eps_i with probability `1/spread`
/// each, uniform inside otherwise.
pub fn noise_at_bounds(gen: &mut Gen, eps: &DVector<f64>, spread: usize) -> DVector<f64> {
    DVector::from_fn(eps.len(), |i, _| match gen.index(spread) {
        0 => eps[i],
        1 => -eps[i],
        _ => eps[i] * gen.unit(),
    })
}

/// The true next state A x + B u + G w with w by [`noise_at_bounds`] (`spread`), the exact
/// value rounded once.
pub fn advance(
    gen: &mut Gen,
    model: &LinearModel,
    x: &DVector<f64>,
    u: &DVector<f64>,
    spread: usize,
) -> DVector<f64> {
    let w = noise_at_bounds(gen, model.eps_w(), spread);
    acc_sum(x.len(), &[(model.a(), x), (model.b(), u), (model.g(), &w)])
}

/// A measurement C x + v of `x` with v by [`noise_at_bounds`] (`spread`), rounded once.
pub fn measure(
    gen: &mut Gen,
    model: &LinearModel,
    x: &DVector<f64>,
    spread: usize,
) -> DVector<f64> {
    let v = noise_at_bounds(gen, model.eps_v(), spread);
    let id = DMatrix::identity(v.len(), v.len());
    acc_sum(v.len(), &[(model.c(), x), (&id, &v)])
}

/// Accurate sum of matrix-vector products (the truth is the exact trajectory rounded once).
pub fn acc_sum(n: usize, parts: &[(&DMatrix<f64>, &DVector<f64>)]) -> DVector<f64> {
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

/// A = Q R Q^-1 with R block-diagonal rotations of radius `radius` (1: marginally stable)
/// and Q random with condition number <= 10; odd n gets a real eigenvalue `radius`.
pub fn dynamics(gen: &mut Gen, n: usize, radius: f64) -> DMatrix<f64> {
    let mut r = DMatrix::zeros(n, n);
    let mut i = 0;
    while i + 1 < n {
        let th = gen.range(0.05, 0.6);
        let rho = if radius >= 1.0 {
            1.0
        } else {
            gen.range(radius * 0.8, radius)
        };
        r[(i, i)] = rho * th.cos();
        r[(i, i + 1)] = -rho * th.sin();
        r[(i + 1, i)] = rho * th.sin();
        r[(i + 1, i + 1)] = rho * th.cos();
        i += 2;
    }
    if i < n {
        r[(i, i)] = radius.min(1.0);
    }
    let q = gen.conditioned(n, 10.0);
    let qi = q.clone().try_inverse().unwrap();
    &q * r * qi
}

/// A random system: n states, m outputs (random rows), q = n noise inputs with G random,
/// one input; `radius` as in [`dynamics`]; `steps` simulated steps.
pub fn random_run(gen: &mut Gen, n: usize, m: usize, radius: f64, steps: usize) -> Run {
    let a = dynamics(gen, n, radius);
    let b = gen.generic_mat(n, 1);
    let g = DMatrix::identity(n, n) + gen.generic_mat(n, n) * 0.3;
    let c = gen.generic_mat(m, n);
    let eps_w = DVector::from_fn(n, |_, _| gen.range(0.02, 0.1));
    let eps_v = DVector::from_fn(m, |_, _| gen.range(0.05, 0.3));
    let h0 = DVector::from_fn(n, |_, _| gen.range(0.5, 2.0));
    let model = LinearModel::new(a, b, g, c, eps_w, eps_v).unwrap();
    simulate(gen, model, h0, steps)
}

/// Simulate from a truth drawn in B(c0, h0) (c0 random near the truth): inputs uniform in
/// [-1, 1], noise by [`noise`].
pub fn simulate(gen: &mut Gen, model: LinearModel, h0: DVector<f64>, steps: usize) -> Run {
    let n = model.state_dim();
    let x = gen.generic_vec(n) * 3.0;
    let c0 = DVector::from_fn(n, |i, _| x[i] + 0.9 * h0[i] * gen.unit());
    let (inputs, outputs, truth) = trajectory(gen, &model, x, steps, 5);
    Run {
        model,
        c0,
        h0,
        inputs,
        outputs,
        truth,
    }
}

/// `steps` steps of the model from `x0` with inputs uniform in [-1, 1] and noise by
/// [`noise_at_bounds`] (`spread`): (inputs K x p, measurements K x m, truth x(0..=K)).
pub fn trajectory(
    gen: &mut Gen,
    model: &LinearModel,
    x0: DVector<f64>,
    steps: usize,
    spread: usize,
) -> (DMatrix<f64>, DMatrix<f64>, Vec<DVector<f64>>) {
    let (p, m) = (model.input_dim(), model.output_dim());
    let mut inputs = DMatrix::zeros(steps, p);
    let mut outputs = DMatrix::zeros(steps, m);
    let mut truth = vec![x0];
    for k in 0..steps {
        let u = DVector::from_fn(p, |_, _| gen.unit());
        let x = advance(gen, model, &truth[k], &u, spread);
        let y = measure(gen, model, &x, spread);
        inputs.set_row(k, &u.transpose());
        outputs.set_row(k, &y.transpose());
        truth.push(x);
    }
    (inputs, outputs, truth)
}

/// The exact interval hull of the feasible set of x(K) given all data of the run's first
/// `k_last` steps: 2n LPs over (x0, w_0..w_{K-1}). Returns (lower, upper). The LP is solved by
/// an interior-point method (about 1e-8 accuracy): a reference for ratios, not a bound.
pub fn exact_hull(run: &Run, k_last: usize) -> (DVector<f64>, DVector<f64>) {
    let model = &run.model;
    let n = model.state_dim();
    let q = model.g().ncols();
    let nv = n + q * k_last;
    // x_k = M z + o with z = (x0, w_0, .., w_{k-1}).
    let mut mk = DMatrix::zeros(n, nv);
    mk.view_mut((0, 0), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    let mut ok = DVector::zeros(n);
    let mut lp = DenseLp::new(nv);
    for k in 0..k_last {
        mk = model.a() * &mk;
        mk.view_mut((0, n + q * k), (n, q)).copy_from(model.g());
        let u = run.inputs.row(k).transpose();
        ok = model.a() * &ok + model.b() * u;
        let cm = model.c() * &mk;
        let co = model.c() * &ok;
        for i in 0..model.output_dim() {
            let y = run.outputs[(k, i)];
            let row: Vec<f64> = cm.row(i).iter().cloned().collect();
            let e = model.eps_v()[i];
            push_interval(&mut lp, row, y - e - co[i], y + e - co[i]);
        }
    }
    for j in 0..nv {
        let (lo, hi) = if j < n {
            (run.c0[j] - run.h0[j], run.c0[j] + run.h0[j])
        } else {
            let e = model.eps_w()[(j - n) % q];
            (-e, e)
        };
        push_bound(&mut lp, j, lo, hi);
    }
    let mut lower = DVector::zeros(n);
    let mut upper = DVector::zeros(n);
    for i in 0..n {
        for sign in [1.0, -1.0] {
            let mut l = lp.clone();
            l.objective = mk.row(i).iter().map(|v| sign * v).collect();
            let sol = l.solve().expect("the true trajectory is feasible");
            let val = sign * sol.objective + ok[i];
            if sign > 0.0 {
                lower[i] = val;
            } else {
                upper[i] = val;
            }
        }
    }
    (lower, upper)
}

/// A degenerate system of dimension n and its run of `steps` steps, by `kind`: 0 zero process
/// noise, 1 zero-width strips (exact measurements), 2 a point start, 3 a singular A (first
/// column zero); marginally stable dynamics, G = I, 1..=n random outputs.
pub fn degenerate_run(gen: &mut Gen, n: usize, kind: usize, steps: usize) -> Run {
    let m = 1 + gen.index(n);
    let mut a = dynamics(gen, n, 1.0);
    let mut eps_w = DVector::from_fn(n, |_, _| gen.range(0.02, 0.1));
    let mut eps_v = DVector::from_fn(m, |_, _| gen.range(0.05, 0.3));
    let mut h0 = DVector::from_fn(n, |_, _| gen.range(0.5, 2.0));
    match kind {
        0 => eps_w.fill(0.0),
        1 => eps_v.fill(0.0),
        2 => h0.fill(0.0),
        _ => a.set_column(0, &DVector::zeros(n)),
    }
    let g = DMatrix::identity(n, n);
    let b = gen.generic_mat(n, 1);
    let c = gen.generic_mat(m, n);
    let model = LinearModel::new(a, b, g, c, eps_w, eps_v).unwrap();
    simulate(gen, model, h0, steps)
}
