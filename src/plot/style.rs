//! The look shared by every figure: the embedded font, sizes, colours and the line conventions of
//! the papers (reference solid, actual dash-dot, desired dashed).
//!
//! The font is DejaVu Sans from the `dejavu` crate, registered with plotters' `ab_glyph` text
//! renderer from embedded bytes, so no system font or fontconfig is needed.

use std::sync::Once;

use plotters::style::{FontStyle, RGBColor};

/// The font family name every text style uses; registered by [`register_fonts`].
pub const FONT: &str = "sans-serif";

/// Figure title size (px).
pub const TITLE_SIZE: u32 = 26;
/// Panel caption size (px).
pub const CAPTION_SIZE: u32 = 20;
/// Axis label size (px).
pub const LABEL_SIZE: u32 = 17;
/// Tick label size (px).
pub const TICK_SIZE: u32 = 14;
/// Legend text size (px).
pub const LEGEND_SIZE: u32 = 15;

/// Width of a figure (px).
pub const WIDTH: u32 = 1200;
/// Height of one panel row (px).
pub const PANEL_HEIGHT: u32 = 380;
/// Extra height for the figure title (px).
pub const TITLE_HEIGHT: u32 = 44;

/// Default stroke width of a data line (px).
pub const LINE_WIDTH: u32 = 2;

/// A colour-blind-safe palette (Okabe–Ito), in series order.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// Colour of series `i`.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Grey of reference lines and grids.
pub const REFERENCE_GREY: RGBColor = RGBColor(90, 90, 90);

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous: the papers' reference trajectory.
    Solid,
    /// Dashes: the papers' desired trajectory.
    Dashed,
    /// Dash-dot: the papers' actual trajectory.
    DashDot,
    /// Dots.
    Dotted,
}

impl Dash {
    /// On/off lengths in pixels, starting with "on"; empty for solid.
    pub fn pattern(self) -> &'static [f32] {
        match self {
            Dash::Solid => &[],
            Dash::Dashed => &[12.0, 7.0],
            Dash::DashDot => &[12.0, 5.0, 3.0, 5.0],
            Dash::Dotted => &[3.0, 4.0],
        }
    }
}

/// The papers' convention for a trajectory's role.
pub mod role {
    use super::Dash;
    /// Reference trajectory (the oscillator's output): solid.
    pub const REFERENCE: Dash = Dash::Solid;
    /// Actual (measured) trajectory: dash-dot.
    pub const ACTUAL: Dash = Dash::DashDot;
    /// Desired trajectory (the patient's): dashed.
    pub const DESIRED: Dash = Dash::Dashed;
}

static FONTS: Once = Once::new();

/// Register the embedded DejaVu Sans (regular and bold) as the `sans-serif` family. Idempotent.
pub fn register_fonts() {
    FONTS.call_once(|| {
        // The bytes are a valid TrueType font shipped by the `dejavu` crate.
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans Bold is a valid font"));
    });
}

/// Round a tick value that is zero up to floating-point noise (relative to the axis `span`) to 0.
pub fn snap(v: f64, span: f64) -> f64 {
    if v.abs() <= 1e-9 * span {
        0.0
    } else {
        v
    }
}

/// Format a tick of a logarithmic axis (at 10^`e`) to two significant digits: 0.25, 0.4, 1.6, 10.
pub fn log_tick(e: f64) -> String {
    let v = 10f64.powf(e);
    let mag = 10f64.powf(v.abs().log10().floor() - 1.0);
    tick((v / mag).round() * mag)
}

/// Format a tick value compactly: no trailing zeros, at most 4 significant decimals.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        // 1e-4, 3.2e-5: one decimal of mantissa at most.
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let decimals = (3.0 - a.log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_are_compact() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(10.0), "10");
        assert_eq!(tick(0.075), "0.075");
        assert_eq!(tick(-1.25), "-1.25");
        assert_eq!(tick(600.0), "600");
        assert_eq!(tick(1e-5), "1e-5");
        assert_eq!(tick(3.162e-7), "3.2e-7");
        assert_eq!(super::log_tick(-0.6), "0.25");
        assert_eq!(super::log_tick(0.2), "1.6");
        assert_eq!(super::log_tick(1.0), "10");
        assert_eq!(super::log_tick(-4.0), "1e-4");
        assert_eq!(tick(super::snap(-1.4e-17, 0.2)), "0");
    }
}
