mod common;
use nalgebra::{DMatrix, DVector};
use smest_core::*;
#[test]
fn scratch() {
    let c = DVector::from_vec(vec![
        1206.6838164825003,
        2375.189572058316,
        3840.0,
        2776.453360871248,
        4096.0,
    ]);
    let t = DMatrix::from_vec(
        5,
        5,
        vec![
            -0.46454236450822206,
            0.670475787759472,
            0.6117463690432197,
            -0.07411394112297431,
            0.5149931715222933,
            -0.8987404530979695,
            0.4620186426690651,
            -0.5625,
            -0.11259743605885753,
            -0.0625,
            0.17806861866065482,
            0.030334248624225513,
            0.3621887034145912,
            -0.40625,
            0.0,
            0.2813458368775237,
            -0.65625,
            -0.30131261105185914,
            -0.6755453428374802,
            -0.7159145503830269,
            1.0,
            -0.6903045132905801,
            -0.45101975615991474,
            -0.26444080870143916,
            0.5562890856480944,
        ],
    );
    let seg = DVector::from_vec(vec![
        0.11418920843012696,
        -0.2663507264367039,
        -0.12229307861059456,
        -0.2741820842753448,
        -0.29056664466457205,
    ]);
    let c = c * 0.0;
    let p = Parallelotope::new(c.clone(), t.clone()).unwrap();
    let r = p.absorb(&seg).unwrap();
    let z = common::oracle::par_plus_segment(&p, &seg);
    let inv = r.generators().clone().try_inverse().unwrap();
    let mut worst = 0.0f64;
    for v in z.all_vertices() {
        let a = &inv * (&v - r.center());
        worst = worst.max(a.amax() - 1.0);
        if !r.contains(&v) {
            println!("out: excess {:e}", a.amax() - 1.0);
        }
    }
    println!(
        "worst {worst:e}; h = {:?}",
        &t.clone().try_inverse().unwrap() * &seg
    );
}
