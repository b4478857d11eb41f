//! Bad identification data gives the typed error, never a NaN or a panic.

use faer::Mat;
use gpc_core::{
    ArxAccumulator, ArxSpec, Channel, DataArray, IdentificationError, LstsqMethod, Segment,
    identify,
};
use ridectl_workspace::{StateSpace, gaussian, rng};

fn plant_data(seed: u64, len: usize, rc: usize) -> (Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let plant = StateSpace::random(&mut r, 3, 2, rc, 0, 0.8);
    let u = gaussian(&mut r, len, rc);
    let y = plant.simulate(&u, &Mat::zeros(len, 0));
    (u, y)
}

fn excitation_error(u: &Mat<f64>, y: &Mat<f64>, spec: &ArxSpec) -> (Vec<Channel>, usize, usize) {
    for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
        let err = identify(
            &spec.clone().method(method),
            &[Segment::new(u.as_ref(), y.as_ref())],
        )
        .unwrap_err();
        let IdentificationError::InsufficientExcitation {
            channels,
            rank,
            needed,
        } = &err
        else {
            panic!("expected InsufficientExcitation, got {err:?}");
        };
        if method == LstsqMethod::Qr {
            return (channels.clone(), *rank, *needed);
        }
    }
    unreachable!()
}

#[test]
fn zero_input_is_not_persistently_exciting() {
    let (_, y) = plant_data(1, 200, 2);
    let u = Mat::<f64>::zeros(200, 2);
    let (channels, rank, needed) = excitation_error(&u, &y, &ArxSpec::new(3, 2, 2));
    assert_eq!(rank, 0);
    assert_eq!(needed, 2 * 4);
    assert!(
        channels.contains(&Channel::Control(0)) && channels.contains(&Channel::Control(1)),
        "{channels:?}"
    );
}

#[test]
fn constant_input_is_not_persistently_exciting() {
    let (mut u, _) = plant_data(2, 200, 1);
    u.fill(3.0);
    let mut r = rng(3);
    let plant = StateSpace::random(&mut r, 3, 2, 1, 0, 0.8);
    let y = plant.simulate(&u, &Mat::zeros(200, 0));
    let (channels, rank, needed) = excitation_error(&u, &y, &ArxSpec::new(3, 2, 1));
    assert_eq!((rank, needed), (1, 4));
    assert_eq!(channels, vec![Channel::Control(0)]);
    let msg = identify(
        &ArxSpec::new(3, 2, 1),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap_err()
    .to_string();
    assert!(
        msg.contains("u[0]") && msg.contains("rank 1") && msg.contains("4"),
        "{msg}"
    );
}

#[test]
fn duplicated_input_channel_is_named() {
    let (u1, _) = plant_data(4, 300, 1);
    let u = Mat::from_fn(300, 2, |k, _| u1[(k, 0)]);
    let mut r = rng(5);
    let plant = StateSpace::random(&mut r, 3, 2, 2, 0, 0.8);
    let y = plant.simulate(&u, &Mat::zeros(300, 0));
    let (channels, rank, needed) = excitation_error(&u, &y, &ArxSpec::new(3, 2, 2));
    assert_eq!((rank, needed), (4, 8));
    assert_eq!(channels.len(), 1, "{channels:?}");
    assert!(matches!(channels[0], Channel::Control(0 | 1)));
}

#[test]
fn dependent_disturbance_is_named_in_streaming_too() {
    let (u, _) = plant_data(6, 300, 1);
    let d = Mat::from_fn(300, 1, |k, _| 2.0 * u[(k, 0)]);
    let mut r = rng(7);
    let plant = StateSpace::random(&mut r, 3, 2, 1, 1, 0.8);
    let y = plant.simulate(&u, &d);
    let spec = ArxSpec::new(2, 2, 1).disturbances(1);
    let exp = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
    let batch = identify(&spec, &[exp]).unwrap_err();
    assert!(
        matches!(
            batch,
            IdentificationError::InsufficientExcitation {
                rank: 3,
                needed: 6,
                ..
            }
        ),
        "{batch:?}"
    );
    let mut acc = ArxAccumulator::new(spec).unwrap();
    acc.push(&exp).unwrap();
    let stream = acc.estimate().unwrap_err();
    let IdentificationError::InsufficientExcitation {
        channels,
        rank,
        needed,
    } = stream
    else {
        panic!("{stream:?}")
    };
    assert_eq!((rank, needed), (3, 6));
    assert_eq!(channels.len(), 1);
}

#[test]
fn too_few_samples_says_how_many() {
    let (u, y) = plant_data(8, 30, 2);
    let spec = ArxSpec::new(8, 2, 2); // n_V = 2 + 8·4 = 34 > 22 windows
    let err = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref())]).unwrap_err();
    assert_eq!(
        err,
        IdentificationError::TooFewSamples {
            samples: 30,
            experiments: 1,
            windows: 22,
            needed: 34,
            needed_samples: 42,
            order: 8
        }
    );
    assert!(
        err.to_string().contains("30 samples") && err.to_string().contains("42"),
        "{err}"
    );
    let mut acc = ArxAccumulator::new(spec).unwrap();
    acc.push(&Segment::new(u.as_ref(), y.as_ref())).unwrap();
    assert!(matches!(
        acc.estimate(),
        Err(IdentificationError::TooFewSamples { windows: 22, .. })
    ));
}

#[test]
fn non_finite_values_are_located() {
    let (u, mut y) = plant_data(9, 100, 2);
    y[(57, 1)] = f64::NAN;
    let err = identify(
        &ArxSpec::new(2, 2, 2),
        &[
            Segment::new(u.as_ref(), u.as_ref().subcols(0, 2)),
            Segment::new(u.as_ref(), y.as_ref()),
        ],
    )
    .unwrap_err();
    let IdentificationError::NonFinite {
        array,
        experiment,
        row,
        column,
        value,
    } = err
    else {
        panic!("{err:?}")
    };
    assert_eq!((array, experiment, row, column), (DataArray::Y, 1, 57, 1));
    assert!(value.is_nan());
    let mut u2 = u.clone();
    u2[(3, 0)] = f64::INFINITY;
    let err = identify(
        &ArxSpec::new(2, 2, 2),
        &[Segment::new(u2.as_ref(), y.as_ref())],
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("u of experiment 0 at row 3, column 0"),
        "{err}"
    );
    // Opposite infinities in one column (their sum is NaN, not infinite), and a value in
    // the last row, past the last full chunk of the eight-way sums.
    let mut u3 = u.clone();
    u3[(98, 1)] = f64::NEG_INFINITY;
    u3[(99, 1)] = f64::INFINITY;
    let err = identify(
        &ArxSpec::new(2, 2, 2),
        &[Segment::new(u3.as_ref(), y.as_ref())],
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("u of experiment 0 at row 98, column 1"),
        "{err}"
    );
}

#[test]
fn shape_and_spec_errors() {
    let (u, y) = plant_data(10, 100, 2);
    let short = u.as_ref().subrows(0, 99);
    let err = identify(&ArxSpec::new(2, 2, 2), &[Segment::new(short, y.as_ref())]).unwrap_err();
    assert!(
        matches!(
            err,
            IdentificationError::ShapeMismatch {
                array: DataArray::U,
                dimension: "rows",
                expected: 100,
                found: 99,
                ..
            }
        ),
        "{err:?}"
    );
    let err = identify(
        &ArxSpec::new(2, 3, 2),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap_err();
    assert!(matches!(
        err,
        IdentificationError::ShapeMismatch {
            array: DataArray::Y,
            dimension: "columns",
            expected: 3,
            found: 2,
            ..
        }
    ));
    let err = identify(
        &ArxSpec::new(2, 2, 2).disturbances(1),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap_err();
    assert!(matches!(
        err,
        IdentificationError::DisturbanceMismatch { .. }
    ));
    assert_eq!(
        identify(
            &ArxSpec::new(0, 2, 2),
            &[Segment::new(u.as_ref(), y.as_ref())]
        )
        .unwrap_err(),
        IdentificationError::InvalidOrder { order: 0 }
    );
    assert_eq!(
        identify(&ArxSpec::new(2, 2, 2), &[]).unwrap_err(),
        IdentificationError::NoData
    );
    for bad in [
        ArxSpec::new(2, 2, 2).ridge(-1.0),
        ArxSpec::new(2, 2, 2).ridge(f64::NAN),
        ArxSpec::new(2, 2, 2).bilinear(vec![2]),
        ArxSpec::new(2, 2, 2).bilinear(vec![0, 0]),
        ArxSpec::new(2, 2, 2).rank_rtol(0.0),
    ] {
        let err = identify(&bad, &[Segment::new(u.as_ref(), y.as_ref())]).unwrap_err();
        assert!(
            matches!(err, IdentificationError::InvalidSpec { .. }),
            "{bad:?}: {err:?}"
        );
    }
}

#[test]
fn over_ordered_noise_free_fit_succeeds_without_nan() {
    let (u, y) = plant_data(11, 400, 2);
    let model = identify(
        &ArxSpec::new(8, 2, 2),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap();
    let rep = model.fit_report().unwrap();
    // n = 3 states, m = 2 outputs: rank = inputs (2·9) + 3 = 21 of 2 + 8·4 = 34.
    assert_eq!((rep.rank, rep.n_regressors), (21, 34));
    assert!(rep.condition_estimate.is_finite());
    for i in 0..=8 {
        assert!(
            model
                .beta(i)
                .col_iter()
                .flat_map(|c| c.iter().copied())
                .all(f64::is_finite)
        );
        if i > 0 {
            assert!(
                model
                    .alpha(i)
                    .col_iter()
                    .flat_map(|c| c.iter().copied())
                    .all(f64::is_finite)
            );
        }
    }
    assert!(
        rep.residual_rms
            .iter()
            .chain(&rep.fit)
            .all(|v| v.is_finite())
    );
    assert!(rep.fit.iter().all(|&f| f > 1.0 - 1e-9), "{:?}", rep.fit);
}
