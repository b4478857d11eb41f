//! RK4 observed order against the matrix exponential of the hand-written linear model.

mod common;

use nalgebra::DVector;
use vehicle_dyn::road::FlatRoad;
use vehicle_dyn::{Integrator, Plant, QuarterCar, QuarterCarParams};

#[test]
fn rk4_order_is_four() {
    let p = QuarterCarParams::hmmwv_modified_front();
    let (a, _) = common::quarter_car_ab(&p);
    let x0 = DVector::from_vec(vec![0.01, 0.002, 0.0, 0.1]);
    let period = 0.02;
    let n_periods = 10;
    let t_end = period * n_periods as f64;
    let exact = common::expm(&(&a * t_end)) * &x0;
    let mut hs = Vec::new();
    let mut errs = Vec::new();
    for substeps in [10, 20, 40, 80, 160] {
        let mut qc = QuarterCar::new(&p, Integrator::new(period, substeps).unwrap()).unwrap();
        qc.set_state(x0.as_slice()).unwrap();
        for _ in 0..n_periods {
            qc.step(&FlatRoad, &[0.0], &mut []).unwrap();
        }
        let x = DVector::from_column_slice(qc.state());
        let e =
            ((&x - &exact).component_div(&DVector::from_vec(vec![0.01, 0.01, 0.1, 0.1]))).amax();
        hs.push(period / substeps as f64);
        errs.push(e);
    }
    let orders: Vec<f64> = (1..hs.len())
        .map(|i| (errs[i - 1] / errs[i]).ln() / (hs[i - 1] / hs[i]).ln())
        .collect();
    // Least-squares slope of log e against log h.
    let lx: Vec<f64> = hs.iter().map(|h| h.ln()).collect();
    let ly: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let slope = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    println!(
        "h = {hs:?}\nerrors = {errs:?}\nlocal orders = {orders:.3?}\nfitted order = {slope:.4}"
    );
    assert!((3.8..=4.2).contains(&slope), "fitted order {slope}");
    let ratios: Vec<f64> = (1..errs.len()).map(|i| errs[i - 1] / errs[i]).collect();
    assert!(
        ratios.iter().all(|r| (12.0..=20.0).contains(r)),
        "halving ratios {ratios:?}"
    );
}
