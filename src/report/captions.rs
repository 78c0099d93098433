//! Captions of the figures rehabtune draws (as listed in `docs/figures.md`), by file stem.

/// The caption of figure `stem` (`gait_period`, `study_heatmap_a__b`, …); a generic one for an
/// unknown name.
pub fn caption(stem: &str) -> String {
    let known = match stem {
        "gait_joints" => "Hip and knee over time: reference y_r (solid), actual q (dash-dot), desired y_d (dashed), in degrees ([G] Fig. 4–6).",
        "gait_joints_zoom" => "Hip and knee over the first and the last two desired periods, side by side.",
        "gait_rrmse" => "RRMSE (G20) per cycle, hip and knee, with the settle thresholds.",
        "gait_period" => "Phase deviation Δs over time; the reference period (2π/Ω and each cycle's measured duration) against the desired period.",
        "bws_force" => "Vertical rope force F_r cos θ against the desired F_d, and the force error after pretension with the ±2.5 N band ([B] Fig. 11–17).",
        "bws_rope_angle" => "Walking: rope angle θ with the ±0.1° band, and the gantry tracking error x_p − x.",
        "bws_plate2" => "Plate-2 excursion x_r − x_r(end of pretension).",
        "bws_patient" => "Patient motion profile x_p, z_p ([B] Fig. 9–10).",
        "full_stacked" => "The full system: joint angles, pelvis height, force error and plate-2 position on one time axis.",
        "study_history" => "Optimisation history: each objective per evaluation in id order and the best so far; evaluations that are not ok as crosses along the top.",
        "study_slices" => "The first objective along each parameter: the others at their best (grid studies) or every evaluation projected onto that parameter (other solvers).",
        "study_sensitivity" => "Every one-parameter slice through the best point, against the offset from the best as a fraction of the parameter's range.",
        "study_pareto" => "Two objectives: every feasible evaluation, the non-dominated front (staircase) and the best point of the first objective.",
        _ => "",
    };
    if !known.is_empty() {
        return known.to_string();
    }
    if let Some(pair) = stem.strip_prefix("study_heatmap_") {
        let (a, b) = pair.split_once("__").unwrap_or((pair, ""));
        return format!(
            "The first objective over {a} and {b}, the other parameters at their best; the best cell outlined."
        );
    }
    if let Some(s) = stem
        .strip_prefix("bws_")
        .and_then(|s| s.strip_suffix("_position_control"))
    {
        return format!(
            "{s}: plate-2 excursion and force error with and without plate-2 position control."
        );
    }
    format!("Figure `{stem}`.")
}
