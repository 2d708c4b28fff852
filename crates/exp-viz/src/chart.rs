//! Minimal charts for benchmark reports: grouped bars and histograms, as SVG.

use std::fmt::Write as _;

use crate::scene::escape;

const FONT: &str = "font-family=\"DejaVu Sans, Arial, sans-serif\"";
const PALETTE: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
];

/// Grouped bar chart: one group per category, one bar per series.
/// `values[series][category]`; `y_max` fixes the axis (for example 1.0 for rates).
#[must_use]
pub fn bar_chart(
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[String],
    values: &[Vec<f64>],
    y_max: Option<f64>,
) -> String {
    let (w, h, left, bottom, top) = (760.0, 420.0, 70.0, 90.0, 40.0);
    let plot_w = w - left - 20.0 - 150.0;
    let plot_h = h - top - bottom;
    let vmax = y_max.unwrap_or_else(|| {
        values
            .iter()
            .flatten()
            .copied()
            .fold(0.0, f64::max)
            .max(1e-9)
            * 1.1
    });
    let mut s = header(w, h, title);
    axes(&mut s, left, top, plot_w, plot_h, vmax, y_label);
    let groups = categories.len().max(1) as f64;
    let gw = plot_w / groups;
    let bw = (gw * 0.8) / series.len().max(1) as f64;
    for (ci, cat) in categories.iter().enumerate() {
        let gx = left + gw * ci as f64 + gw * 0.1;
        for (si, vals) in values.iter().enumerate() {
            let v = vals.get(ci).copied().unwrap_or(0.0);
            let bh = (v / vmax).clamp(0.0, 1.0) * plot_h;
            if bh <= 0.0 {
                continue;
            }
            let x = gx + bw * si as f64;
            let _ = writeln!(
                s,
                "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"{}\"/>",
                top + plot_h - bh,
                bw * 0.92,
                PALETTE[si % PALETTE.len()]
            );
        }
        let cx = gx + gw * 0.4;
        let _ = writeln!(
            s,
            "<text x=\"{cx:.1}\" y=\"{:.1}\" {FONT} font-size=\"11\" text-anchor=\"end\" transform=\"rotate(-30 {cx:.1} {:.1})\">{}</text>",
            top + plot_h + 16.0,
            top + plot_h + 16.0,
            escape(cat)
        );
    }
    for (si, name) in series.iter().enumerate() {
        let y = top + 10.0 + 20.0 * si as f64;
        let x = w - 160.0;
        let _ = writeln!(
            s,
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"14\" height=\"12\" fill=\"{}\"/>",
            y - 10.0,
            PALETTE[si % PALETTE.len()]
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{y:.1}\" {FONT} font-size=\"12\">{}</text>",
            x + 20.0,
            escape(name)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Histogram of `samples` in `bins` equal bins over `[lo, hi]` (values outside are clamped
/// into the end bins).
#[must_use]
pub fn histogram(
    title: &str,
    x_label: &str,
    samples: &[f64],
    lo: f64,
    hi: f64,
    bins: usize,
) -> String {
    let (w, h, left, bottom, top) = (640.0, 380.0, 70.0, 60.0, 40.0);
    let plot_w = w - left - 20.0;
    let plot_h = h - top - bottom;
    let bins = bins.max(1);
    let mut counts = vec![0usize; bins];
    let width = (hi - lo).max(1e-12);
    for &v in samples.iter().filter(|v| v.is_finite()) {
        let b = (((v - lo) / width) * bins as f64)
            .floor()
            .clamp(0.0, bins as f64 - 1.0) as usize;
        counts[b] += 1;
    }
    let cmax = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let mut s = header(w, h, title);
    axes(&mut s, left, top, plot_w, plot_h, cmax, "runs");
    let bw = plot_w / bins as f64;
    for (i, &c) in counts.iter().enumerate() {
        let bh = c as f64 / cmax * plot_h;
        if c == 0 {
            continue;
        }
        let _ = writeln!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"{}\" stroke=\"white\"/>",
            left + bw * i as f64,
            top + plot_h - bh,
            bw,
            PALETTE[0]
        );
    }
    for k in 0..=4 {
        let v = lo + width * f64::from(k) / 4.0;
        let x = left + plot_w * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" {FONT} font-size=\"11\" text-anchor=\"middle\">{}</text>",
            top + plot_h + 16.0,
            fmt_num(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" {FONT} font-size=\"12\" text-anchor=\"middle\">{}</text>",
        left + plot_w / 2.0,
        h - 14.0,
        escape(x_label)
    );
    s.push_str("</svg>\n");
    s
}

fn header(w: f64, h: f64, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">"
    );
    let _ = writeln!(
        s,
        "<rect width=\"{w:.0}\" height=\"{h:.0}\" fill=\"white\"/>"
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"24\" {FONT} font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\">{}</text>",
        w / 2.0,
        escape(title)
    );
    s
}

fn axes(s: &mut String, left: f64, top: f64, plot_w: f64, plot_h: f64, vmax: f64, y_label: &str) {
    let _ = writeln!(
        s,
        "<path d=\"M{left:.1},{top:.1} L{left:.1},{:.1} L{:.1},{:.1}\" stroke=\"#222\" fill=\"none\"/>",
        top + plot_h,
        left + plot_w,
        top + plot_h
    );
    for k in 0..=4 {
        let v = vmax * f64::from(k) / 4.0;
        let y = top + plot_h - plot_h * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            "<path d=\"M{:.1},{y:.1} L{:.1},{y:.1}\" stroke=\"#ddd\"/>",
            left,
            left + plot_w
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" {FONT} font-size=\"11\" text-anchor=\"end\">{}</text>",
            left - 6.0,
            y + 4.0,
            fmt_num(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"16\" y=\"{:.1}\" {FONT} font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.1})\">{}</text>",
        top + plot_h / 2.0,
        top + plot_h / 2.0,
        escape(y_label)
    );
}

fn fmt_num(v: f64) -> String {
    if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}
