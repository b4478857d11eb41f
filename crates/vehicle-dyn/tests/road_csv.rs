//! CSV road loader: good variants, a corpus of bad files (each error names file and line),
//! and the shipped road files against their generators.

use std::path::Path;
use vehicle_dyn::road::{
    CurbRoad, PERRYMAN3_SURROGATE_SEED, RoadProfile, SineRoad, TabulatedRoad, Track, WheelInputs,
    WheelRoad, perryman3_surrogate,
};

#[test]
fn accepts_bom_crlf_quotes_blank_lines_and_one_track() {
    let r = TabulatedRoad::from_csv_str(
        "\u{feff}distance_m,left_m,right_m\r\n0,0,1\r\n\r\n\"2\",\"0.5\",3\r\n",
        "a.csv",
    )
    .unwrap();
    assert_eq!(r.height_m(Track::Left, 1.0), 0.25);
    assert_eq!(r.height_m(Track::Right, 1.0), 2.0);
    assert_eq!(r.slope(Track::Right, 1.0), 1.0);
    // Outside the table the end heights are held.
    assert_eq!(r.height_m(Track::Left, -5.0), 0.0);
    assert_eq!(r.height_m(Track::Left, 9.0), 0.5);
    assert_eq!(r.height_m(Track::Left, f64::NAN), 0.0);
    let one = TabulatedRoad::from_csv_str("distance_m,left_m\n0,1\n1,2\n", "b.csv").unwrap();
    assert_eq!(one.height_m(Track::Right, 0.5), 1.5);
}

#[test]
fn bad_files_name_the_file_and_line() {
    let cases: &[(&str, &str)] = &[
        ("", "bad.csv:0:"),
        ("distance_m,left_m\n", "bad.csv:0:"),
        ("distance_m,left_m\n0,0\n", "bad.csv:0:"),
        ("distance_m,left_m\n0,0\n1,abc\n", "bad.csv:3:"),
        ("distance_m,left_m\n0,0\n1,NaN\n", "bad.csv:3:"),
        ("distance_m,left_m\n0,0\n1,inf\n", "bad.csv:3:"),
        ("distance_m,left_m\n0,0\n1,1e400\n", "bad.csv:3:"),
        ("distance_m,left_m\n0,0\n2,0\n1,0\n", "bad.csv:4:"),
        ("distance_m,left_m\n0,0\n0,0\n", "bad.csv:3:"),
        ("distance_m,left_m\n0,0\n1,0,3\n", "bad.csv:3:"),
        ("distance_m,left_m,right_m\n0,0,0\n1,0\n", "bad.csv:3:"),
        ("x,z\n0,0\n1,0\n", "bad.csv:1:"),
        ("distance_m\n0\n1\n", "bad.csv:1:"),
        ("distance_m,left_m\n0,0\n\n\n5,\n", "bad.csv:5:"),
    ];
    for (text, prefix) in cases {
        let e = TabulatedRoad::from_csv_str(text, "bad.csv").expect_err(text);
        let msg = e.to_string();
        assert!(msg.starts_with(prefix), "{text:?}: {msg}");
    }
    let e = TabulatedRoad::from_csv_path(Path::new("/nonexistent/road.csv")).unwrap_err();
    assert!(e.to_string().starts_with("/nonexistent/road.csv"), "{e}");
}

fn shipped(name: &str) -> TabulatedRoad {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../roads")
        .join(name);
    TabulatedRoad::from_csv_path(&p).unwrap()
}

#[test]
fn shipped_roads_match_their_generators() {
    let sine = shipped("sine.csv");
    let curb = shipped("curb.csv");
    let perry = shipped("perryman3_surrogate.csv");
    let gen_p = perryman3_surrogate(PERRYMAN3_SURROGATE_SEED);
    let mut worst: f64 = 0.0;
    for i in 0..5000 {
        let x = i as f64 * 0.0491;
        for t in [Track::Left, Track::Right] {
            worst =
                worst.max((sine.height_m(t, x) - SineRoad::report().height_m(t, x)).abs() / 100.0);
            worst = worst.max((perry.height_m(t, x) - gen_p.height_m(t, x)).abs());
            if (x - 30.0).abs() > 1e-3 && (x - 40.0).abs() > 1e-3 {
                worst = worst.max((curb.height_m(t, x) - CurbRoad::report().height_m(t, x)).abs());
            }
        }
    }
    // Sine: linear interpolation at 0.05 m of a 10 m wave errs by ≤ A (πΔx/λ)²/2 = 1.2e-5 m.
    assert!(worst <= 1.3e-5 / 100.0 + 1e-7, "{worst:e}");
    let z = perry.heights_m(Track::Left);
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
    println!(
        "perryman3_surrogate.csv: {} points, left RMS {:.1} mm",
        z.len(),
        rms * 1e3
    );
    assert!((0.025..=0.038).contains(&rms));
}

#[test]
fn rear_axle_sees_the_front_road_delayed_by_wheelbase_over_speed() {
    let road = perryman3_surrogate(1);
    let (v, l) = (40.0 / 3.6, 3.3);
    let w = WheelInputs::new(&road, v, l).starting_at(10.0);
    let tau = l / v; // 0.297 s, not a multiple of any sample time
    let (mut z1, mut v1, mut z2, mut v2) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    // Heights agree; slopes may differ where rounding puts the two positions on either side
    // of a table point, so the velocity is checked against the profile slope instead.
    for k in 0..100 {
        let t = 0.5 + 0.0137 * k as f64;
        w.sample(t, &mut z1, &mut v1);
        w.sample(t + tau, &mut z2, &mut v2);
        for side in 0..2 {
            assert!((z2[2 + side] - z1[side]).abs() <= 1e-12);
        }
        assert!((v1[0] - v * road.slope(Track::Left, 10.0 + v * t)).abs() <= 1e-12);
        assert!((v2[3] - v * road.slope(Track::Right, 10.0 + v * (t + tau) - l)).abs() <= 1e-12);
    }
    // Preview: d(t … t+hd−1) for the four tires.
    let mut d = [[0.0; 4]; 8];
    w.preview(1.0, 0.01, &mut d);
    for (k, row) in d.iter().enumerate() {
        w.sample(1.0 + 0.01 * k as f64, &mut z1, &mut v1);
        assert_eq!(*row, z1);
    }
}

#[test]
fn both_tracks_is_two_single_track_lookups_bit_for_bit() {
    // A uniform grid (the O(1) segment estimate, with points on its segment boundaries) and
    // a non-uniform one (binary search), inside, on the ends and outside the table.
    let uniform = perryman3_surrogate(PERRYMAN3_SURROGATE_SEED);
    let uneven = TabulatedRoad::new(
        vec![0.0, 0.3, 0.35, 1.0, 2.5],
        vec![0.0, 0.01, -0.02, 0.03, 0.0],
        vec![0.01, 0.0, 0.02, -0.01, 0.04],
    )
    .unwrap();
    for (road, end) in [(&uniform, 250.0), (&uneven, 2.5)] {
        let mut xs: Vec<f64> = (0..=4000)
            .map(|i| -1.0 + i as f64 * (end + 2.0) / 4000.0)
            .collect();
        xs.extend(road.distances_m().iter().copied());
        xs.extend([f64::NAN, 0.05, 0.1, 0.15000000000000002, end]);
        // In one batch (the segment kept from one distance to the next): the same bits.
        let (mut hb, mut sb) = (vec![[0.0; 2]; xs.len()], vec![[0.0; 2]; xs.len()]);
        road.both_tracks_at(&xs, &mut hb, &mut sb);
        for (k, &x) in xs.iter().enumerate() {
            let (h, s) = road.both_tracks(x);
            assert_eq!(
                hb[k].map(f64::to_bits),
                h.map(f64::to_bits),
                "batch height at {x}"
            );
            assert_eq!(
                sb[k].map(f64::to_bits),
                s.map(f64::to_bits),
                "batch slope at {x}"
            );
        }
        for x in xs {
            let (h, s) = road.both_tracks(x);
            for (k, track) in [Track::Left, Track::Right].into_iter().enumerate() {
                let (hk, sk) = road.height_and_slope(track, x);
                assert_eq!(h[k].to_bits(), hk.to_bits(), "{track:?} height at {x}");
                assert_eq!(s[k].to_bits(), sk.to_bits(), "{track:?} slope at {x}");
                assert_eq!(hk.to_bits(), road.height_m(track, x).to_bits(), "at {x}");
                assert_eq!(sk.to_bits(), road.slope(track, x).to_bits(), "at {x}");
            }
        }
    }
}

#[test]
fn sample_times_is_sample_at_each_time() {
    let w = WheelInputs::new(
        perryman3_surrogate(PERRYMAN3_SURROGATE_SEED),
        20.0 / 3.6,
        3.3,
    )
    .starting_at(3.3);
    // Stage times within and across segments and batches of the full-car path (more than
    // its 32 per call), backwards, off both ends of the table and NaN.
    let mut times = vec![0.0, 0.0005, 0.001, 7.25, 1e3, f64::NAN, -1.0, 7.0, 6.9];
    times.extend((0..80).map(|k| 2.0 + 0.0005 * k as f64));
    let rows = times.len();
    for n in [1, 4] {
        let (mut z, mut v) = (vec![9.0; rows * n + 1], vec![9.0; rows * n + 1]);
        w.sample_times(&times, n, &mut z, &mut v);
        for (k, &t) in times.iter().enumerate() {
            let (mut zk, mut vk) = (vec![0.0; n], vec![0.0; n]);
            w.sample(t, &mut zk, &mut vk);
            let bits = |a: &[f64]| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&z[k * n..(k + 1) * n]), bits(&zk), "n {n}, t {t}");
            assert_eq!(bits(&v[k * n..(k + 1) * n]), bits(&vk), "n {n}, t {t}");
        }
        // The incomplete last row is left alone.
        assert_eq!((z[rows * n], v[rows * n]), (9.0, 9.0));
    }
    w.sample_times(&times, 0, &mut [], &mut []);
}

#[test]
fn preview_is_the_road_the_plant_samples_bit_for_bit() {
    // Analytic roads evaluate height and slope together in `sample` (one sin_cos for the
    // sine road), so the preview must take the same path to show the plant's road.
    fn check<R: RoadProfile>(road: R, v: f64) {
        let w = WheelInputs::new(road, v, 3.3);
        let mut d = [[0.0; 4]; 8];
        let (mut z, mut vz) = ([0.0; 4], [0.0; 4]);
        for t0 in [0.0, 2.71, 3.3, 5.0] {
            w.preview(t0, 0.01, &mut d);
            for (k, row) in d.iter().enumerate() {
                w.sample(t0 + 0.01 * k as f64, &mut z, &mut vz);
                assert_eq!(
                    row.map(f64::to_bits),
                    z.map(f64::to_bits),
                    "t {t0} + {k}·0.01"
                );
            }
        }
    }
    check(SineRoad::report(), 40.0 / 3.6);
    check(CurbRoad::report(), 20.0 / 3.6);
    check(perryman3_surrogate(PERRYMAN3_SURROGATE_SEED), 20.0 / 3.6);
}
