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
    let (w, h, top) = (760.0, 420.0, 40.0);
    let (left, bottom) = label_margins(categories, w);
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

/// The width and height of a category label of [`bar_chart`] (11 px, turned 30 degrees)
/// from its anchor at its end, pixels: about 0.6 em per character.
fn label_extent(label: &str) -> (f64, f64) {
    let len = label.chars().count() as f64 * 11.0 * 0.6;
    let (sin, cos) = 30.0_f64.to_radians().sin_cos();
    (len * cos + 11.0 * sin, len * sin + 11.0 * cos)
}

/// The left and bottom margins of a [`bar_chart`] `w` pixels wide: at least 70 and 90, and
/// enough that every category label, anchored under the middle of its group, stays inside
/// the picture (the left margin at most half the width).
fn label_margins(categories: &[String], w: f64) -> (f64, f64) {
    let n = categories.len().max(1) as f64;
    // Label `i` is anchored at x = left + gw (i + 0.5), with gw = (w - left - 170) / n, and
    // reaches `extent` left of it: x - extent >= 4, solved for `left` (a = (i + 0.5) / n).
    let left = categories
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let a = (i as f64 + 0.5) / n;
            (label_extent(c).0 + 4.0 - (w - 170.0) * a) / (1.0 - a)
        })
        .fold(70.0, f64::max)
        .min(w / 2.0);
    let bottom = categories
        .iter()
        .map(|c| 16.0 + label_extent(c).1 + 4.0)
        .fold(90.0, f64::max);
    (left, bottom)
}

/// How a histogram divides its range into bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bins {
    /// `n` bins of equal width over `[lo, hi]`.
    Linear {
        /// Left end of the first bin.
        lo: f64,
        /// Right end of the last bin.
        hi: f64,
        /// Number of bins (at least 1 is used).
        n: usize,
    },
    /// `n` bins of equal width in `log10` over `[lo, hi]`, `0 < lo < hi`: for heavy-tailed
    /// samples such as planning times, where equal bins put nearly everything in the first.
    Log {
        /// Left end of the first bin (positive).
        lo: f64,
        /// Right end of the last bin.
        hi: f64,
        /// Number of bins (at least 1 is used).
        n: usize,
    },
}

impl Bins {
    /// `n` log bins from the smallest to the largest positive finite sample (one value
    /// gets the decade around it; no positive sample, `[1, 10]`).
    #[must_use]
    pub fn log_over(samples: &[f64], n: usize) -> Self {
        let (lo, hi) = samples
            .iter()
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if !lo.is_finite() {
            return Self::Log {
                lo: 1.0,
                hi: 10.0,
                n,
            };
        }
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            let (a, b) = (lo / 10f64.sqrt(), lo * 10f64.sqrt());
            // At the ends of the floating-point range, a decade may not fit.
            if a > 0.0 && b.is_finite() {
                (a, b)
            } else {
                (lo, lo)
            }
        };
        Self::Log { lo, hi, n }
    }

    /// Number of bins.
    #[must_use]
    pub fn len(&self) -> usize {
        match *self {
            Self::Linear { n, .. } | Self::Log { n, .. } => n.max(1),
        }
    }

    /// Always false: a histogram has at least one bin.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Where `v` falls along the axis, 0 at `lo` and 1 at `hi` (outside for values outside;
    /// `None` for NaN and infinities, and for values not above 0 on a log axis, which are
    /// counted in the first bin by [`Bins::index`]).
    fn fraction(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        match *self {
            Self::Linear { lo, hi, .. } => Some((v - lo) / (hi - lo).max(1e-12)),
            Self::Log { lo, hi, .. } => {
                // Differences of logarithms: a ratio hi / lo may overflow.
                (v > 0.0 && lo > 0.0)
                    .then(|| (v.log10() - lo.log10()) / (hi.log10() - lo.log10()).max(1e-12))
            }
        }
    }

    /// The bin `v` is counted in: values outside the range go to the end bins, as do values
    /// not above 0 on a log axis (to the first); `None` for NaN and infinities.
    #[must_use]
    pub fn index(&self, v: f64) -> Option<usize> {
        if !v.is_finite() {
            return None;
        }
        let n = self.len();
        let f = self.fraction(v).unwrap_or(0.0);
        Some(((f * n as f64).floor().clamp(0.0, n as f64 - 1.0)) as usize)
    }

    /// How many of `samples` fall in each bin ([`Bins::index`]).
    #[must_use]
    pub fn counts(&self, samples: &[f64]) -> Vec<usize> {
        let mut counts = vec![0usize; self.len()];
        for b in samples.iter().filter_map(|&v| self.index(v)) {
            counts[b] += 1;
        }
        counts
    }

    /// The axis labels: text and position along the axis (0 to 1). For linear bins about
    /// five round values (1, 2 or 5 times a power of ten apart), written to the step's
    /// decimals; for log bins the powers of ten in range (every few on a range of many
    /// decades), with 2 and 5 times them when the range spans fewer than three decades.
    /// A range that yields fewer than two, or is degenerate (not finite, empty, not
    /// positive on a log axis), is labelled at its ends.
    fn ticks(&self) -> Vec<(String, f64)> {
        let ends = |lo: f64, hi: f64| vec![(fmt_num(lo), 0.0), (fmt_num(hi), 1.0)];
        let mut out = Vec::new();
        match *self {
            Self::Linear { lo, hi, .. } => {
                let step = nice_step((hi - lo) / 5.0);
                if !(lo.is_finite() && hi.is_finite() && hi > lo && step > 0.0) {
                    return ends(lo, hi);
                }
                // A relative slack, so that 0.3 / 0.1 = 2.9999999999999996 keeps its tick.
                let first = (lo / step - 1e-9).ceil();
                let last = (hi / step + 1e-9).floor();
                if !(first.is_finite() && last.is_finite()) || last - first > MAX_TICKS {
                    return ends(lo, hi);
                }
                let decimals = (-step.log10().floor()).max(0.0) as usize;
                let mut k = first;
                while k <= last {
                    // + 0.0: no "-0" label.
                    let v = k * step + 0.0;
                    out.push((format!("{v:.decimals$}"), self.fraction(v).unwrap_or(0.0)));
                    k += 1.0;
                }
            }
            Self::Log { lo, hi, .. } => {
                if !(lo > 0.0 && hi.is_finite() && hi > lo) {
                    return ends(lo, hi);
                }
                let steps: &[f64] = if (hi / lo).log10() < 3.0 {
                    &[1.0, 2.0, 5.0]
                } else {
                    &[1.0]
                };
                let first = lo.log10().floor().max(-323.0) as i32;
                let last = hi.log10().ceil().min(308.0) as i32;
                // Every `stride`-th decade, so that no more than MAX_TICKS are placed.
                let stride = ((f64::from(last - first) / MAX_TICKS).ceil() as i32).max(1);
                for e in (first..=last).step_by(stride as usize) {
                    for m in steps {
                        let v = m * 10f64.powi(e);
                        if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                            let text = if (-4..=6).contains(&e) {
                                let decimals = usize::try_from(-e).unwrap_or(0);
                                format!("{v:.decimals$}")
                            } else {
                                format!("{m:.0}e{e}")
                            };
                            out.push((text, self.fraction(v).unwrap_or(0.0)));
                        }
                    }
                }
            }
        }
        if out.len() < 2 {
            let (Self::Linear { lo, hi, .. } | Self::Log { lo, hi, .. }) = *self;
            return ends(lo, hi);
        }
        out
    }
}

/// Most ticks [`Bins::ticks`] places along an axis.
const MAX_TICKS: f64 = 40.0;

/// The smallest of 1, 2 and 5 times a power of ten not below `raw` (1 for a `raw` not
/// above 0 or not finite; 0 where `raw` is too small for a power of ten).
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * p)
}

/// Histogram of `samples` over `bins`, its bars counting what `y_label` names (for example
/// "plans" or "runs"). Values outside the range are counted in the end bins; NaN and
/// infinities are left out.
#[must_use]
pub fn histogram(title: &str, x_label: &str, y_label: &str, samples: &[f64], bins: Bins) -> String {
    let (w, h, left, bottom, top) = (640.0, 380.0, 70.0, 60.0, 40.0);
    let plot_w = w - left - 20.0;
    let plot_h = h - top - bottom;
    let counts = bins.counts(samples);
    // The count axis in whole numbers: four gridlines a round whole number apart (1, 2
    // or 5 times a power of ten).
    let highest = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let cmax = 4.0 * nice_step(highest / 4.0).max(1.0).ceil();
    let mut s = header(w, h, title);
    axes(&mut s, left, top, plot_w, plot_h, cmax, y_label);
    let bw = plot_w / counts.len() as f64;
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
    for (text, f) in bins.ticks() {
        let x = left + plot_w * f;
        let _ = writeln!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" {FONT} font-size=\"11\" text-anchor=\"middle\">{}</text>",
            top + plot_h + 16.0,
            escape(&text)
        );
    }
    let x_label = match bins {
        Bins::Linear { .. } => x_label.to_owned(),
        Bins::Log { .. } => format!("{x_label} (log scale)"),
    };
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" {FONT} font-size=\"12\" text-anchor=\"middle\">{}</text>",
        left + plot_w / 2.0,
        h - 14.0,
        escape(&x_label)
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
    // The axis title beside the tick labels, however wide the margin.
    let yx = (left - 54.0).max(16.0);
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
        "<text x=\"{yx:.1}\" y=\"{:.1}\" {FONT} font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 {yx:.1} {:.1})\">{}</text>",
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
    } else if v.abs() >= 0.01 || v == 0.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.1e}")
    }
}
