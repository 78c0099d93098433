//! The declared metric schemas of the systems: names, shapes and what a running simulation
//! bounds ([`super::Partial`]); tested against what the systems produce.

use super::{Partial, Schema, Shape};

/// The metrics of the gait system \[G\] (`GaitMetrics`).
pub fn gait() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("rrmse_hip", Series),
        ("rrmse_knee", Series),
        ("window_start", Series),
        ("period", Series),
        ("ref_cycle_start", Series),
        ("settle_cycle_hip", Scalar),
        ("settle_cycle_knee", Scalar),
        ("settle_threshold", Series),
        ("final_period", Scalar),
        ("desired_period", Scalar),
        ("fit_failures", Events),
    ])
    .bounds(&[
        // Per-window RRMSE (≥ 0), per-cycle periods and their reference start times (rising):
        // each entry is final when its window or cycle ends.
        (
            "rrmse_hip",
            Partial::Prefix {
                nonneg: true,
                increasing: false,
            },
        ),
        (
            "rrmse_knee",
            Partial::Prefix {
                nonneg: true,
                increasing: false,
            },
        ),
        (
            "period",
            Partial::Prefix {
                nonneg: true,
                increasing: false,
            },
        ),
        (
            "ref_cycle_start",
            Partial::Prefix {
                nonneg: true,
                increasing: true,
            },
        ),
        (
            "window_start",
            Partial::Prefix {
                nonneg: true,
                increasing: true,
            },
        ),
        (
            "fit_failures",
            Partial::Prefix {
                nonneg: false,
                increasing: false,
            },
        ),
    ])
}

/// The metrics of the body-weight support \[B\] (`BwsMetrics`).
pub fn bws() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("stopped_at", Scalar),
        ("scenario", Label),
        ("position_control", Label),
        ("end_time", Scalar),
        ("desired_force", Scalar),
        ("force_error_max", Scalar),
        ("force_error_rms", Scalar),
        ("force_window_start", Scalar),
        ("rope_angle_max_deg", Scalar),
        ("plate2_min", Scalar),
        ("plate2_max", Scalar),
        ("rise_time", Scalar),
        ("settle_time", Scalar),
        ("steady_state_error", Scalar),
        ("estops", Events),
        ("slack_events", Events),
        ("slack_time", Scalar),
        ("rope_force_min", Scalar),
        ("rope_stretch_min", Scalar),
        ("control_ticks", Scalar),
    ])
    .group("saturation", &["cylinder", "winch", "gantry"])
    .bounds(&[
        // Running maxima and minima over their windows (B: docs/model.md §3.5), the last
        // exceedance of the settling band, sums of the slack time, counts of ticks and events.
        ("end_time", Partial::Rising),
        ("force_error_max", Partial::Rising),
        ("rope_angle_max_deg", Partial::Rising),
        ("plate2_max", Partial::Rising),
        ("plate2_min", Partial::Falling),
        ("settle_time", Partial::Rising),
        ("slack_time", Partial::Rising),
        ("rope_force_min", Partial::Falling),
        ("rope_stretch_min", Partial::Falling),
        ("control_ticks", Partial::Rising),
        (
            "estops",
            Partial::Prefix {
                nonneg: false,
                increasing: false,
            },
        ),
        (
            "slack_events",
            Partial::Prefix {
                nonneg: false,
                increasing: false,
            },
        ),
    ])
}

/// The metrics of the full system: `gait.*`, `bws.*`, and `coupling.*` (`CouplingMetrics`, all
/// numbers).
pub fn full() -> Schema {
    Schema::new(&[("status", Shape::Label)])
        .nest("gait", gait())
        .nest("bws", bws())
        .group(
            "coupling",
            &[
                "stride_length",
                "pelvis_mean",
                "pelvis_peak_to_peak",
                "pelvis_peak_to_peak_last_cycle",
                "pelvis_bumps_last_cycle",
                "stance_changes_per_cycle",
                "speed_mean",
                "speed_min",
                "speed_max",
                "cycles",
                "gait_start",
            ],
        )
}

/// The metrics of the synthetic test system (a run that does not diverge).
pub fn synthetic() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("f", Scalar),
        ("err", Series),
        ("q_final", Scalar),
    ])
    .bounds(&[(
        "err",
        Partial::Prefix {
            nonneg: true,
            increasing: false,
        },
    )])
}
