//! A figure: a title over a grid of panels, written as PNG and SVG side by side.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::heatmap::Heatmap;
use super::raster::TextRaster;
use super::style::{self, FONT};
use super::xy::{err, XyChart};

/// One panel of a figure.
#[derive(Debug, Clone)]
pub enum Panel {
    /// An x–y chart (lines, markers, scatter, Pareto front).
    Xy(XyChart),
    /// A heatmap with its colour bar.
    Heatmap(Heatmap),
}

impl From<XyChart> for Panel {
    fn from(c: XyChart) -> Self {
        Panel::Xy(c)
    }
}

impl From<Heatmap> for Panel {
    fn from(h: Heatmap) -> Self {
        Panel::Heatmap(h)
    }
}

impl Panel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        legend_w: u32,
    ) -> anyhow::Result<()> {
        match self {
            Panel::Xy(c) => c.draw_with_legend(area, legend_w),
            Panel::Heatmap(h) => h.draw(area),
        }
    }
}

/// A titled grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title across the top.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Width in pixels.
    pub width: u32,
    /// Height of one row of panels in pixels.
    pub panel_height: u32,
}

impl Figure {
    /// An empty one-column figure.
    pub fn new(title: &str) -> Self {
        Figure {
            title: title.to_string(),
            panels: Vec::new(),
            columns: 1,
            width: style::WIDTH,
            panel_height: style::PANEL_HEIGHT,
        }
    }

    /// Add a panel.
    pub fn panel(mut self, p: impl Into<Panel>) -> Self {
        self.panels.push(p.into());
        self
    }

    /// Lay the panels out in `n` columns (wider figure for n > 1).
    pub fn columns(mut self, n: usize) -> Self {
        self.columns = n.max(1);
        if n > 1 {
            self.width = 1500;
        }
        self
    }

    /// Set the height of one row of panels.
    pub fn panel_height(mut self, h: u32) -> Self {
        self.panel_height = h;
        self
    }

    /// Pixel size (width, height).
    pub fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().div_ceil(self.columns).max(1) as u32;
        (self.width, style::TITLE_HEIGHT + rows * self.panel_height)
    }

    /// Draw onto `root` (which must have [`Figure::size`]).
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        style::register_fonts();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(style::TITLE_HEIGHT);
        let title_style = (FONT, style::TITLE_SIZE)
            .into_font()
            .style(FontStyle::Bold)
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
        let (w, h) = top.dim_in_pixel();
        top.draw_text(&self.title, &title_style, (w as i32 / 2, h as i32 / 2 + 2))
            .map_err(err)?;
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let cells = body.split_evenly((rows, self.columns));
        // Panels in one column share the legend width, so their plots line up.
        let mut legend_w = vec![0; self.columns];
        for (i, (p, a)) in self.panels.iter().zip(&cells).enumerate() {
            if let Panel::Xy(c) = p {
                let col = i % self.columns;
                legend_w[col] = legend_w[col].max(c.legend_width(a));
            }
        }
        for (i, (p, a)) in self.panels.iter().zip(&cells).enumerate() {
            p.draw(a, legend_w[i % self.columns])?;
        }
        Ok(())
    }

    /// Write `dir/stem.png` and `dir/stem.svg`; returns both paths.
    pub fn save(&self, dir: &Path, stem: &str) -> anyhow::Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir)?;
        let size = self.size();
        let png = dir.join(format!("{stem}.png"));
        {
            let root = TextRaster(BitMapBackend::new(&png, size)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        let svg = dir.join(format!("{stem}.svg"));
        {
            let root = SVGBackend::new(&svg, size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        Ok(vec![png, svg])
    }

    /// Render into an RGB buffer of [`Figure::size`] (for tests and previews).
    pub fn render_rgb(&self) -> anyhow::Result<Vec<u8>> {
        let (w, h) = self.size();
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = TextRaster(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        Ok(buf)
    }

    /// Render as SVG text.
    pub fn render_svg(&self) -> anyhow::Result<String> {
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size()).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        Ok(s)
    }
}
