//! Physics properties of the body-weight-support simulation: static balance, the unilateral
//! rope, integrator convergence, robustness of the reporting (literal bounds, too slow a
//! controller), and the safety events. Every tolerance is stated where it is asserted.

use rehabtune::bws::plant::ix;
use rehabtune::bws::{simulate, BwsConfig, EventKind, ScenarioKind, Status};

fn cfg(kind: ScenarioKind) -> BwsConfig {
    let mut c = BwsConfig::default();
    c.apply_scenario(kind);
    c
}

/// Static balance of eqs (8)–(10) with the patient at rest and the force loop settled (end of the
/// 5 s pretension step), hand-derived from the default parameters:
/// - rope: F_r cos θ = F_d, θ = 0 → F_r = 600 N (to 1 N, the B-1 steady-state error);
/// - plate 2, (9): 2F_s = 2F_r + f_r, |f_r| ≤ F_st,r = 3 N → |F_s − F_r| ≤ 1.5 N;
/// - plate 1, (8): τ_m1 = α(2F_s + f_l), α = lead/(2πη1) = 0.01/(2π·0.9) = 1.76839e-3 m/rad,
///   so τ_m1 = 2.1221 N·m ± α·F_st,l = ±0.0212 N·m (plus the 1 N force tolerance: ±0.0035 N·m);
/// - spring compression Δs = F_s/K_s1 = 0.06 m; with the winch braked the rope stretch
///   Δs2 = F_r/K_s2 = 0.12 m comes from plate 2 alone: x_r − x_r0 = 0.06 m, x_l = 0.12 m;
/// - winch, (10), with position control: plate 2 back at s0 and τ_m2 = (r/(j2η2))(F_r + f_v)
///   = (0.03/9)·600 = 2.0 N·m ± (0.03/9)·F_st,v = ±0.02 N·m (plus 1 N: ±0.0033 N·m); rope reeled
///   in k_r θ2 = Δs2 = 0.12 m → θ2 = 0.12/0.003 = 40 rad;
/// - gantry: no lateral force, τ_m3 = 0 (to 1e-9 N·m).
#[test]
fn static_balance_at_rest_matches_hand_derived_values() {
    let alpha = 0.01 / (std::f64::consts::TAU * 0.9);
    for pc in [false, true] {
        let mut c = cfg(ScenarioKind::Step);
        c.position_control.enabled = pc;
        if pc {
            // The 2 mm deadband stops the plate-2 hunting at rest (docs/model.md §3.3).
            c.position_control.deadband = 0.002;
        }
        let run = simulate(&c, true).unwrap();
        let s = run.series.as_ref().unwrap();
        let n = s.t.len() - 1;
        let (f_r, f_s) = (s.f_r[n], s.f_s[n]);
        assert!((f_r - 600.0).abs() <= 1.0, "pc={pc}: F_r {f_r} N");
        assert!(
            (f_s - f_r).abs() <= 1.5,
            "pc={pc}: F_s {f_s} N vs F_r {f_r} N"
        );
        let tau1 = run.final_torques.cylinder;
        assert!(
            (tau1 - alpha * 2.0 * 600.0).abs() <= alpha * 12.0 + alpha * 2.0 * 1.0,
            "pc={pc}: τ_m1 {tau1} N·m, expected 2.1221 ± 0.0247"
        );
        assert!(run.final_torques.gantry.abs() < 1e-9);
        let x = run.final_state;
        let ds = 0.2 - (x[ix::XR] - x[ix::XL]);
        assert!((ds - 0.06).abs() <= 1.5e-4, "pc={pc}: Δs {ds} m"); // ±1.5 N / K_s1
        if pc {
            let tau2 = run.final_torques.winch;
            let g = 0.03 / 9.0;
            assert!(
                (tau2 - g * 600.0).abs() <= g * 6.0 + g * 1.0,
                "τ_m2 {tau2} N·m, expected 2.0 ± 0.0233"
            );
            // Plate 2 back within the 2 mm deadband of s0 (+1 mm for the integrator's approach).
            assert!((x[ix::XR] - 0.2).abs() <= 0.003, "x_r {}", x[ix::XR]);
            assert!((x[ix::TH2] - 40.0).abs() <= 1.0, "θ2 {} rad", x[ix::TH2]); // ±3 mm of rope
        } else {
            assert!((x[ix::XR] - 0.26).abs() <= 1e-3, "x_r {}", x[ix::XR]); // ±2 N / (2 K_s2)
            assert!((x[ix::XL] - 0.12).abs() <= 1.5e-3, "x_l {}", x[ix::XL]);
            assert_eq!(x[ix::TH2], 0.0, "the braked winch holds θ2");
            assert_eq!(run.final_torques.winch, 0.0);
        }
    }
}

/// The rope never pushes: the patient rises 0.3 m in 10 ms (a 30 m/s jolt: faster than the
/// series-elastic unit and the winch can take in rope — at 50 ms the springs' own extension,
/// 2·0.06 m of rope, and the cylinder still keep it taut), so the rope goes slack; F_r stays ≥ 0
/// throughout and the run reports slack events and a negative rope stretch instead of a
/// negative force.
#[test]
fn rope_never_pushes_and_slack_is_reported() {
    let mut c = cfg(ScenarioKind::Squat);
    c.scenario.squat.depth = 0.3;
    c.scenario.squat.hold = 1.0;
    c.scenario.squat.up = 0.01;
    let run = simulate(&c, true).unwrap();
    let m = &run.metrics;
    assert_eq!(m.status, Status::Ok);
    let s = run.series.as_ref().unwrap();
    let min = s.f_r.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(min >= 0.0, "negative rope force {min} N");
    assert!(m.rope_force_min >= 0.0);
    assert_eq!(m.rope_force_min, 0.0, "the rope must have gone slack");
    assert!(!m.slack_events.is_empty(), "no slack event");
    assert!(m
        .slack_events
        .iter()
        .all(|e| e.kind == EventKind::RopeSlack));
    // The first slack begins during the rise: τ ∈ [2.5, 2.51] s after pretension.
    let t0 = m.slack_events[0].time;
    assert!((7.5..=7.51).contains(&t0), "first slack at {t0} s: {m:?}");
    assert!(m.rope_stretch_min.unwrap() < 0.0);
    assert!(m.slack_time > 0.0);
    // Slow squat: the rope stays taut.
    let m = simulate(&cfg(ScenarioKind::Squat), false).unwrap().metrics;
    assert!(m.slack_events.is_empty() && m.rope_stretch_min.unwrap() > 0.0);
}

/// Largest |ΔF_r| between two walking runs at plant steps `h` and `h / 2`, compared at every
/// 5 kHz control tick (both hold the same torques over the same instants).
fn walking_rope_force_change_on_halving(h: f64) -> f64 {
    let mut c = cfg(ScenarioKind::Walk);
    c.control.plant_step = h;
    let a = simulate(&c, true).unwrap();
    c.control.plant_step = h / 2.0;
    let b = simulate(&c, true).unwrap();
    let (sa, sb) = (a.series.unwrap(), b.series.unwrap());
    assert_eq!(sa.t.len(), sb.t.len());
    sa.f_r
        .iter()
        .zip(&sb.f_r)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The plant step (docs/model.md §2.5): halving the default RK4 step (one step per control tick,
/// 2e-4 s, to 1e-4 s) moves F_r by at most 0.01 N anywhere in the walking scenario (measured
/// 0.004 N), and halving 1e-4 s to 5e-5 s by at most 0.01 N too (measured 0.0013 N).
#[test]
fn rk4_step_halving_changes_rope_force_by_less_than_0_01_newton() {
    assert_eq!(BwsConfig::default().control.plant_step, 2e-4);
    for h in [2e-4, 1e-4] {
        let worst = walking_rope_force_change_on_halving(h);
        assert!(worst <= 0.01, "h = {h} s: max |ΔF_r| {worst} N > 0.01 N");
    }
}

/// The effect of the default plant step on the figures of \[B\] (docs/model.md §2.5): against
/// two plant steps per control tick (1e-4 s), walking's maximum force error moves by less than
/// 1e-3 N (measured 6e-5 N), the step's settle time not at all, and the squat's plate-2
/// excursion by less than 1e-6 m (measured 3e-10 m).
#[test]
fn one_plant_step_per_control_tick_leaves_the_paper_figures_unchanged() {
    let pair = |kind: ScenarioKind| {
        let mut c = cfg(kind);
        let coarse = simulate(&c, false).unwrap().metrics;
        c.control.plant_step = 1e-4;
        let fine = simulate(&c, false).unwrap().metrics;
        assert_eq!((coarse.status, fine.status), (Status::Ok, Status::Ok));
        (coarse, fine)
    };
    let (coarse, fine) = pair(ScenarioKind::Walk);
    let (a, b) = (
        coarse.force_error_max.unwrap(),
        fine.force_error_max.unwrap(),
    );
    assert!(
        (a - b).abs() < 1e-3,
        "walking max force error {a} N vs {b} N"
    );
    let (coarse, fine) = pair(ScenarioKind::Step);
    assert!(coarse.settle_time.is_some());
    assert_eq!(coarse.settle_time, fine.settle_time);
    let (coarse, fine) = pair(ScenarioKind::Squat);
    let excursion = |m: &rehabtune::bws::BwsMetrics| m.plate2_min.abs().max(m.plate2_max.abs());
    let (a, b) = (excursion(&coarse), excursion(&fine));
    assert!(
        (a - b).abs() < 1e-6,
        "squat plate-2 excursion {a} m vs {b} m"
    );
}

/// The literal bounds (A21, A26/A28): ρ1 ≈ 46 N·m against a 7 N·m drive runs the cylinder
/// saturated most of the time, without NaN; the saturation fraction is reported (> 0.5 for the
/// cylinder) and every figure is finite.
#[test]
fn literal_bounds_run_saturated_without_nan() {
    let mut c = cfg(ScenarioKind::Walk);
    c.control.bounds = rehabtune::bws::config::Bounds::Literal;
    let m = simulate(&c, false).unwrap().metrics;
    assert_eq!(m.status, Status::Ok);
    assert!(
        m.saturation.cylinder > 0.5,
        "cylinder saturation {}",
        m.saturation.cylinder
    );
    for v in [
        m.force_error_max.unwrap(),
        m.force_error_rms.unwrap(),
        m.rope_angle_max_deg,
        m.plate2_min,
        m.plate2_max,
        m.saturation.cylinder,
        m.saturation.winch,
        m.saturation.gantry,
    ] {
        assert!(v.is_finite());
    }
    assert!((0.0..=1.0).contains(&m.saturation.winch));
}

/// The default gains sampled at 1 kHz: the Δs_d reference filter (ω T_c = 1 > 0.83) and the
/// cylinder's sliding gains ((k_r1 + ρ1/Φ1) T_c/σ ≈ 2.4) are unstable. The run is reported as
/// diverged with its time, within the pretension; the JSON holds no NaN.
#[test]
fn default_gains_at_1_khz_are_reported_as_diverged() {
    let mut c = cfg(ScenarioKind::Walk);
    c.control.rate = 1000.0;
    let m = simulate(&c, false).unwrap().metrics;
    assert_eq!(m.status, Status::Diverged);
    let t = m.diverged_at.expect("time of divergence");
    assert!(t > 0.0 && t < 5.0, "diverged at {t} s");
    assert_eq!(m.end_time, t);
    let json = serde_json::to_string(&m.to_json()).unwrap();
    assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
    assert_eq!(m.to_json()["status"], "diverged");
    // At 2 kHz, (k_r1 + ρ1/Φ1) T_c/σ ≈ 1.2 and ω T_c = 0.5: still stable.
    c.control.rate = 2000.0;
    assert_eq!(simulate(&c, false).unwrap().metrics.status, Status::Ok);
}

/// E-stops: walking with the raw onset (speed jumps to 1.3 m/s, θ ≈ 2.5°) and F_latm = 20 N
/// (θ_max = atan(20/600) = 1.91°) raises the rope-angle event just after the onset (within
/// 0.5 s); with the smooth onset it does not.
#[test]
fn raw_onset_with_tight_lateral_limit_raises_the_rope_angle_estop() {
    let mut c = cfg(ScenarioKind::Walk);
    c.scenario.walk.smooth_onset = false;
    c.safety.lateral_force_max = 20.0;
    let m = simulate(&c, false).unwrap().metrics;
    let ev: Vec<_> = m
        .estops
        .iter()
        .filter(|e| e.kind == EventKind::RopeAngle)
        .collect();
    assert!(!ev.is_empty(), "no rope-angle e-stop: {:?}", m.estops);
    assert!(ev[0].time >= 5.0 && ev[0].time < 5.5, "at {} s", ev[0].time);
    assert!(m.rope_angle_max_deg > 20f64.atan2(600.0).to_degrees());

    c.scenario.walk.smooth_onset = true;
    let m = simulate(&c, false).unwrap().metrics;
    assert!(m.estops.iter().all(|e| e.kind != EventKind::RopeAngle));
}

/// E-stops: the squat without position control leaves the ±0.10 m plate-2 range. Plate 2 starts
/// the squat at s0 + 0.06 m and moves at −Δż/2 = −(0.5/1.5)/2 m/s: the event is due at
/// t = 5 + 2·(0.10 + 0.06)/(0.5/1.5) = 5.96 s (to 0.05 s). With `halt` the run stops there.
#[test]
fn squat_without_position_control_raises_the_plate_range_estop() {
    let mut c = cfg(ScenarioKind::Squat);
    c.position_control.enabled = false;
    let m = simulate(&c, false).unwrap().metrics;
    let ev: Vec<_> = m
        .estops
        .iter()
        .filter(|e| e.kind == EventKind::PlateRange)
        .collect();
    // Once: it re-enters the range on the way up (back to s0 + 0.06 m) and stays there.
    assert_eq!(ev.len(), 1, "{:?}", m.estops);
    assert!((ev[0].time - 5.96).abs() <= 0.05, "at {} s", ev[0].time);

    c.safety.halt = true;
    let m = simulate(&c, false).unwrap().metrics;
    assert_eq!(m.status, Status::Stopped);
    assert!((m.end_time - ev[0].time).abs() < 1e-9);
    assert_eq!(m.to_json()["status"], "stopped");
}

/// A CSV patient motion that samples the squat's piecewise-linear profile at its corners
/// reproduces the squat exactly (linear interpolation is exact there; ẋ_p = ẍ_p = 0).
#[test]
fn csv_motion_reproduces_the_squat() {
    let dir = std::env::temp_dir().join(format!("rehabtune-bws-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("squat.csv");
    std::fs::write(
        &path,
        "t,x_p,z_p\n0,0,1.0\n1.5,0,0.5\n3.5,0,0.5\n5.0,0,1.0\n7.0,0,1.0\n",
    )
    .unwrap();
    let squat = simulate(&cfg(ScenarioKind::Squat), false).unwrap().metrics;
    let mut c = cfg(ScenarioKind::Csv);
    c.scenario.csv.path = path.to_string_lossy().into_owned();
    let csv = simulate(&c, false).unwrap().metrics;
    assert!((csv.end_time - 12.0).abs() < 1e-9);
    assert!((csv.plate2_min - squat.plate2_min).abs() < 1e-9);
    assert!((csv.force_error_max.unwrap() - squat.force_error_max.unwrap()).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();
}
