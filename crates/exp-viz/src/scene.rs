//! A small SVG scene in world coordinates (metres, y up), with a legend and a scale bar.

use std::fmt::Write as _;

use exp_core::{Ellipse, Footprint, Global, Map, Obstacle, Se2};

/// Stroke and fill of a drawn item.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Stroke colour (any SVG colour), or `none`.
    pub stroke: String,
    /// Stroke width in pixels.
    pub stroke_px: f64,
    /// Fill colour, or `none`.
    pub fill: String,
    /// Overall opacity, 0..1.
    pub opacity: f64,
    /// Dash pattern in pixels (`None` for solid).
    pub dash: Option<(f64, f64)>,
}

impl Style {
    /// A solid line.
    #[must_use]
    pub fn line(stroke: &str, stroke_px: f64) -> Self {
        Self {
            stroke: stroke.into(),
            stroke_px,
            fill: "none".into(),
            opacity: 1.0,
            dash: None,
        }
    }

    /// A filled shape with an outline.
    #[must_use]
    pub fn filled(fill: &str, stroke: &str, opacity: f64) -> Self {
        Self {
            stroke: stroke.into(),
            stroke_px: 1.0,
            fill: fill.into(),
            opacity,
            dash: None,
        }
    }

    /// The same style dashed.
    #[must_use]
    pub fn dashed(mut self, on: f64, off: f64) -> Self {
        self.dash = Some((on, off));
        self
    }

    fn attrs(&self) -> String {
        let mut s = format!(
            "stroke=\"{}\" stroke-width=\"{:.2}\" fill=\"{}\" opacity=\"{:.3}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
            self.stroke, self.stroke_px, self.fill, self.opacity
        );
        if let Some((a, b)) = self.dash {
            let _ = write!(s, " stroke-dasharray=\"{a:.1} {b:.1}\"");
        }
        s
    }
}

/// A scene: world-space drawing with a fixed pixel scale, legend and scale bar.
#[derive(Debug, Clone)]
pub struct Scene {
    min: [f64; 2],
    max: [f64; 2],
    px_per_m: f64,
    margin_px: f64,
    legend_px: f64,
    title: String,
    body: String,
    legend: Vec<(Style, String)>,
    notes: Vec<String>,
}

impl Scene {
    /// An empty scene showing the rectangle `[min, max]` at `px_per_m` pixels per metre.
    #[must_use]
    pub fn new(min: [f64; 2], max: [f64; 2], px_per_m: f64) -> Self {
        Self {
            min,
            max,
            px_per_m,
            margin_px: 24.0,
            legend_px: 330.0,
            title: String::new(),
            body: String::new(),
            legend: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// A scene of a map: its bounds, then the obstacles drawn in grey.
    #[must_use]
    pub fn of_map(map: &Map, px_per_m: f64) -> Self {
        let mut s = Self::new(map.bounds.min, map.bounds.max, px_per_m);
        s.rect_outline(map.bounds.min, map.bounds.max, &Style::line("#333", 2.0));
        let obstacle = Style::filled("#9a9a9a", "#555", 1.0);
        for o in &map.obstacles {
            s.obstacle(o, &obstacle);
        }
        s.legend_entry(obstacle, "obstacle");
        s
    }

    /// Sets the title line.
    pub fn title(&mut self, title: impl Into<String>) -> &mut Self {
        self.title = title.into();
        self
    }

    /// Adds a text line under the legend (a summary figure).
    pub fn note(&mut self, text: impl Into<String>) -> &mut Self {
        self.notes.push(text.into());
        self
    }

    /// Adds a legend entry.
    pub fn legend_entry(&mut self, style: Style, label: impl Into<String>) -> &mut Self {
        self.legend.push((style, label.into()));
        self
    }

    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.margin_px + (x - self.min[0]) * self.px_per_m,
            self.margin_px + 24.0 + (self.max[1] - y) * self.px_per_m,
        )
    }

    fn points_attr(&self, pts: &[[f64; 2]]) -> String {
        let mut s = String::with_capacity(pts.len() * 16);
        for p in pts {
            let (x, y) = self.px(p[0], p[1]);
            let _ = write!(s, "{x:.1},{y:.1} ");
        }
        s
    }

    /// A polyline through world points.
    pub fn polyline(&mut self, pts: &[[f64; 2]], style: &Style) -> &mut Self {
        if pts.len() >= 2 {
            let p = self.points_attr(pts);
            let _ = writeln!(self.body, "<polyline points=\"{p}\" {}/>", style.attrs());
        }
        self
    }

    /// A closed polygon through world points.
    pub fn polygon(&mut self, pts: &[[f64; 2]], style: &Style) -> &mut Self {
        let p = self.points_attr(pts);
        let _ = writeln!(self.body, "<polygon points=\"{p}\" {}/>", style.attrs());
        self
    }

    /// A circle.
    pub fn circle(&mut self, c: [f64; 2], r_m: f64, style: &Style) -> &mut Self {
        let (x, y) = self.px(c[0], c[1]);
        let _ = writeln!(
            self.body,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.2}\" {}/>",
            (r_m * self.px_per_m).max(0.5),
            style.attrs()
        );
        self
    }

    /// A dot of a fixed pixel radius.
    pub fn dot(&mut self, c: [f64; 2], r_px: f64, style: &Style) -> &mut Self {
        let (x, y) = self.px(c[0], c[1]);
        let _ = writeln!(
            self.body,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r_px:.1}\" {}/>",
            style.attrs()
        );
        self
    }

    /// An ellipse (for example a k-sigma position ellipse).
    pub fn ellipse(&mut self, e: &Ellipse, style: &Style) -> &mut Self {
        let (x, y) = self.px(e.center[0], e.center[1]);
        // SVG rotates clockwise with y down: a world angle a is -a on screen.
        let _ = writeln!(
            self.body,
            "<ellipse cx=\"{x:.1}\" cy=\"{y:.1}\" rx=\"{:.2}\" ry=\"{:.2}\" transform=\"rotate({:.2} {x:.1} {y:.1})\" {}/>",
            (e.semi_major * self.px_per_m).max(0.6),
            (e.semi_minor * self.px_per_m).max(0.6),
            -e.angle.to_degrees(),
            style.attrs()
        );
        self
    }

    /// An axis-aligned rectangle outline.
    pub fn rect_outline(&mut self, min: [f64; 2], max: [f64; 2], style: &Style) -> &mut Self {
        self.polygon(
            &[
                [min[0], min[1]],
                [max[0], min[1]],
                [max[0], max[1]],
                [min[0], max[1]],
            ],
            style,
        )
    }

    /// A footprint placed at a global pose, with a short heading tick.
    pub fn footprint<B>(
        &mut self,
        fp: &Footprint,
        pose: &Se2<Global, B>,
        style: &Style,
    ) -> &mut Self {
        for outline in fp.outlines() {
            let pts: Vec<[f64; 2]> = outline
                .iter()
                .map(|p| {
                    let q = pose.transform_point(&exp_core::na::Point2::new(p[0], p[1]));
                    [q.x, q.y]
                })
                .collect();
            self.polygon(&pts, style);
        }
        let r = fp.bounding_radius() * 0.8;
        let tip = pose.transform_point(&exp_core::na::Point2::new(r, 0.0));
        let mut tick = Style::line(&style.stroke, style.stroke_px.max(1.0));
        tick.opacity = style.opacity.max(0.5);
        self.polyline(&[[pose.x(), pose.y()], [tip.x, tip.y]], &tick)
    }

    /// An obstacle of the map format.
    pub fn obstacle(&mut self, o: &Obstacle, style: &Style) -> &mut Self {
        match o {
            Obstacle::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
                let pts: Vec<[f64; 2]> = [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]
                    .iter()
                    .map(|p| {
                        [
                            center[0] + c * p[0] - s * p[1],
                            center[1] + s * p[0] + c * p[1],
                        ]
                    })
                    .collect();
                self.polygon(&pts, style)
            }
            Obstacle::Circle { center, radius } => self.circle(*center, *radius, style),
            Obstacle::Polygon { points } => self.polygon(points, style),
        }
    }

    /// A text label at a world point.
    pub fn label(&mut self, at: [f64; 2], text: &str, size_px: f64, color: &str) -> &mut Self {
        let (x, y) = self.px(at[0], at[1]);
        let _ = writeln!(
            self.body,
            "<text x=\"{x:.1}\" y=\"{y:.1}\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"{size_px:.1}\" fill=\"{color}\">{}</text>",
            escape(text)
        );
        self
    }

    /// The finished SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        let w_world = (self.max[0] - self.min[0]) * self.px_per_m;
        let h_world = (self.max[1] - self.min[1]) * self.px_per_m;
        let width = w_world + 2.0 * self.margin_px + self.legend_px;
        let height = (h_world + 2.0 * self.margin_px + 48.0)
            .max(120.0 + 22.0 * (self.legend.len() + self.notes.len()) as f64);
        let font = "font-family=\"DejaVu Sans, Arial, sans-serif\"";
        let mut s = String::with_capacity(self.body.len() + 4096);
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\">"
        );
        let _ = writeln!(
            s,
            "<rect x=\"0\" y=\"0\" width=\"{width:.0}\" height=\"{height:.0}\" fill=\"white\"/>"
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"20\" {font} font-size=\"15\" font-weight=\"bold\" fill=\"#222\">{}</text>",
            self.margin_px,
            escape(&self.title)
        );
        s.push_str(&self.body);
        // Scale bar: 1 m (or 2 m when small), bottom left.
        let bar_m = if self.px_per_m < 30.0 { 2.0 } else { 1.0 };
        let (x0, y0) = (self.margin_px, self.margin_px + 24.0 + h_world + 16.0);
        let x1 = x0 + bar_m * self.px_per_m;
        let _ = writeln!(
            s,
            "<path d=\"M{x0:.1},{y0:.1} L{x1:.1},{y0:.1} M{x0:.1},{:.1} L{x0:.1},{:.1} M{x1:.1},{:.1} L{x1:.1},{:.1}\" stroke=\"#222\" stroke-width=\"2\"/>",
            y0 - 4.0,
            y0 + 4.0,
            y0 - 4.0,
            y0 + 4.0
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" {font} font-size=\"12\" fill=\"#222\">{bar_m:.0} m</text>",
            x1 + 6.0,
            y0 + 4.0
        );
        // Legend.
        let lx = self.margin_px * 2.0 + w_world;
        let mut ly = self.margin_px + 40.0;
        let _ = writeln!(
            s,
            "<text x=\"{lx:.1}\" y=\"{:.1}\" {font} font-size=\"13\" font-weight=\"bold\" fill=\"#222\">Legend</text>",
            ly - 14.0
        );
        for (style, label) in &self.legend {
            let mut sw = style.clone();
            sw.stroke_px = sw.stroke_px.max(1.5);
            let _ = writeln!(
                s,
                "<rect x=\"{lx:.1}\" y=\"{:.1}\" width=\"22\" height=\"12\" {}/>",
                ly - 5.0,
                sw.attrs()
            );
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" {font} font-size=\"12\" fill=\"#222\">{}</text>",
                lx + 30.0,
                ly + 6.0,
                escape(label)
            );
            ly += 22.0;
        }
        ly += 10.0;
        for n in &self.notes {
            let _ = writeln!(
                s,
                "<text x=\"{lx:.1}\" y=\"{ly:.1}\" {font} font-size=\"12\" fill=\"#222\">{}</text>",
                escape(n)
            );
            ly += 18.0;
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Escapes text for SVG.
#[must_use]
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
