use nalgebra::{DMatrix, DVector};
use smest_core::{batch_hull, Box as SBox, LinearModel, LinearSetFilter, SetShape, StateSet};
fn main() {
    let n = 6;
    let k = 350;
    let m = 4;
    let mut s: u64 = 12345;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut a = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.1 * rnd());
    let norm = a.clone().singular_values().max();
    a *= 0.98 / norm;
    let b = DMatrix::from_fn(n, 1, |_, _| rnd());
    let g = DMatrix::identity(n, n);
    let c = DMatrix::from_fn(m, n, |_, _| rnd());
    let ew = DVector::repeat(n, 0.05);
    let ev = DVector::repeat(m, 0.1);
    let model = LinearModel::new(
        a.clone(),
        b.clone(),
        g.clone(),
        c.clone(),
        ew.clone(),
        ev.clone(),
    )
    .unwrap();
    let mut x = DVector::from_fn(n, |_, _| rnd());
    let init = SBox::from_center(DVector::zeros(n), DVector::repeat(n, 2.0)).unwrap();
    let mut u = DMatrix::zeros(k, 1);
    let mut y = DMatrix::zeros(k, m);
    let mut truth = vec![];
    for t in 0..k {
        u[(t, 0)] = rnd();
        let w = DVector::from_fn(n, |_, _| 0.05 * rnd());
        x = &a * &x + &b * u[(t, 0)] + w;
        let v = DVector::from_fn(m, |_, _| 0.1 * rnd());
        let yy = &c * &x + v;
        for i in 0..m {
            y[(t, i)] = yy[i];
        }
        truth.push(x.clone());
    }
    let t0 = std::time::Instant::now();
    let h = batch_hull(&model, &StateSet::Box(init.clone()), &u, &y, Some(&[k - 1])).unwrap();
    println!("time {:?} fallbacks {}", t0.elapsed(), h.fallbacks);
    let mut f =
        LinearSetFilter::new(model, StateSet::Box(init), SetShape::Parallelotope, 1).unwrap();
    let sets = f.run(&u, &y).unwrap();
    let bb = sets[k - 1].bounding_box();
    for i in 0..n {
        println!(
            "{i}: [{:.9}, {:.9}] inner [{:.9}, {:.9}] truth {:.4} par [{:.4},{:.4}]",
            h.lower[(0, i)],
            h.upper[(0, i)],
            h.inner_lower[(0, i)],
            h.inner_upper[(0, i)],
            truth[k - 1][i],
            bb.lower()[i],
            bb.upper()[i]
        );
    }
}
