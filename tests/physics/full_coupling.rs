//! The gait → BWS coupling in isolation: pelvis height of the default desired gait, stride
//! length from the leg geometry, the smooth maximum, the sampled-motion interpolation, and the
//! `full.*` configuration checks.

use rehabtune::bws::scenario::{Motion, Sampled, Scenario};
use rehabtune::config::{ConfigError, Layers, Origin};
use rehabtune::full::coupling::{pelvis_of_gait, periodic_maxima, smooth_max, stride_length};
use rehabtune::gait::leg::Leg;
use rehabtune::gait::{desired_trajectories, GaitConfig};
use rehabtune::Config;

fn leg_and_desired() -> (Leg, [rehabtune::gait::trajectory::Fourier; 2]) {
    let cfg = GaitConfig::default();
    (
        Leg::new(&cfg.leg),
        desired_trajectories(&cfg.desired).unwrap(),
    )
}

fn pelvis(eps: f64) -> (f64, usize, usize) {
    let (leg, d) = leg_and_desired();
    let p = pelvis_of_gait(&leg, &d, 2000, eps);
    let h: Vec<f64> = p.iter().map(|v| v.1).collect();
    let lo = h.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let changes = (0..p.len())
        .filter(|&i| p[i].2 != p[(i + 1) % p.len()].2)
        .count();
    (hi - lo, periodic_maxima(&h), changes)
}

/// The pelvis height (C4) of the default desired gait has the double bump of walking and a
/// peak-to-peak amplitude in [3, 8] cm. Without a foot model it is near 6 cm (measured 6.25 cm;
/// asserted in [5.5, 7] cm), above the 4–5 cm of real walking. The default double-support blend
/// (ε = 0.02 m) keeps both properties.
#[test]
fn pelvis_of_default_desired_gait_has_double_bump_and_amplitude() {
    let (pp, bumps, changes) = pelvis(0.0);
    println!("literal max: peak-to-peak {pp:.4} m, {bumps} maxima, {changes} stance changes");
    assert_eq!(bumps, 2, "double bump per cycle");
    assert_eq!(changes, 2, "two changes of stance leg per cycle");
    assert!((0.03..=0.08).contains(&pp), "peak-to-peak {pp} m");
    assert!(
        (0.055..=0.07).contains(&pp),
        "near 6 cm without a foot: {pp} m"
    );

    let eps = Config::default().full.stance_blend;
    let (pp, bumps, _) = pelvis(eps);
    println!("blend ε = {eps} m: peak-to-peak {pp:.4} m, {bumps} maxima");
    assert_eq!(bumps, 2);
    assert!((0.03..=0.08).contains(&pp), "peak-to-peak {pp} m");
}

/// (C7) by hand from the default desired gait at φ = 0 (hip 30.19°, knee 5.445°) and φ = π
/// (hip −7.35°, knee 6.31°) with L1 = 0.429 m, L2 = 0.4305 m: 2·(0.396 + 0.157) ≈ 1.106 m.
#[test]
fn stride_length_from_leg_geometry() {
    let (leg, d) = leg_and_desired();
    let l = stride_length(&leg, &d);
    assert!((l - 1.106).abs() < 0.005, "stride {l} m");
}

/// The smooth maximum: ε = 0 is max(a, b); its derivative matches a central difference (1e-8).
#[test]
fn smooth_max_and_its_rate() {
    assert_eq!(smooth_max(1.0, 2.0, 0.5, 3.0, 0.0), (1.0, 2.0));
    assert_eq!(smooth_max(0.2, 2.0, 0.5, 3.0, 0.0), (0.5, 3.0));
    let (a, ad, b, bd, e) = (0.80, -0.3, 0.79, 0.2, 0.02);
    let f = |t: f64| smooth_max(a + ad * t, ad, b + bd * t, bd, e).0;
    let h = 1e-6;
    let fd = (f(h) - f(-h)) / (2.0 * h);
    let (m, md) = smooth_max(a, ad, b, bd, e);
    assert!((md - fd).abs() < 1e-8, "{md} vs {fd}");
    assert!(m >= a.max(b) && m <= a.max(b) + e);
}

/// The sampled patient motion of the BWS: cubic Hermite reproduces a cubic exactly (1e-12),
/// its derivative too; at rest before the first and after the last sample.
#[test]
fn sampled_motion_is_cubic_hermite() {
    let dt = 0.01;
    let n = 101;
    let p = |t: f64| t * t * t - 2.0 * t * t + 0.5 * t;
    let pd = |t: f64| 3.0 * t * t - 4.0 * t + 0.5;
    let ts: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let m = Sampled {
        dt,
        x: ts.iter().map(|&t| p(t)).collect(),
        xd: ts.iter().map(|&t| pd(t)).collect(),
        xdd: ts.iter().map(|&t| 6.0 * t - 4.0).collect(),
        z: ts.iter().map(|&t| 1.0 + 0.1 * p(t)).collect(),
        zd: ts.iter().map(|&t| 0.1 * pd(t)).collect(),
    };
    let sc = Scenario {
        pretension: 5.0,
        z0: 1.0,
        duration: 5.0 + m.end(),
        motion: Motion::Sampled(m),
    };
    for &tau in &[0.0013, 0.25, 0.3337, 0.999] {
        let s = sc.sample(5.0 + tau);
        assert!((s.x - p(tau)).abs() < 1e-12);
        assert!((s.xd - pd(tau)).abs() < 1e-10);
        assert!((s.z - 1.0 - 0.1 * p(tau)).abs() < 1e-12);
        assert!((s.xdd - (6.0 * tau - 4.0)).abs() < 1e-10);
        assert_eq!(sc.position(5.0 + tau), (s.x, s.z));
    }
    let before = sc.sample(2.0);
    assert_eq!((before.x, before.z, before.xd), (0.0, 1.0, 0.0));
    let after = sc.sample(7.0);
    assert!((after.x - p(1.0)).abs() < 1e-12 && after.xd == 0.0);
}

/// `full.*` values out of range and unknown keys are refused with the key.
#[test]
fn full_configuration_errors() {
    let build = |a: &str| {
        let mut l = Layers::new(&Config::default(), Origin::Default);
        l.set(a)?;
        l.build()
    };
    for (a, key) in [
        ("full.stance_blend=-0.01", "full.stance_blend"),
        ("full.stride_length=0", "full.stride_length"),
        ("full.onset=-1", "full.onset"),
        ("full.sway_amplitude=2", "full.sway_amplitude"),
    ] {
        let e = build(a).unwrap_err();
        assert!(matches!(e, ConfigError::OutOfRange(_)), "{a}: {e}");
        assert!(e.to_string().contains(key), "{a}: {e}");
    }
    let e = build("full.no_such_key=1").unwrap_err();
    assert!(e.to_string().contains("no_such_key"), "{e}");
    let c = build("full.stride_length=1.2").unwrap();
    assert_eq!(c.full.stride_length, Some(1.2));
    // the printed defaults read back
    let text = Config::default().to_toml();
    assert!(text.contains("[full]"));
    let back: Config = toml::from_str(&text).unwrap();
    assert_eq!(back, Config::default());
}
