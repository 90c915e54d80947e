//! The SVG writer behind [`super::render`]: layout, linear scales, "nice"
//! ticks, and the elements of a chart. Every coordinate written is finite
//! (non-finite data points are skipped, degenerate ranges widened), every
//! text is XML-escaped, and the output depends only on the chart.

use std::fmt::Write;

use super::{Chart, SeriesKind};

/// Colour-blind-safe palette (Okabe and Ito), cycled over series.
const PALETTE: [&str; 8] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442",
];

/// Height of a chart without category labels, px.
const HEIGHT: f64 = 440.0;
const MIN_WIDTH: f64 = 720.0;
const MAX_WIDTH: f64 = 2400.0;
const LEFT: f64 = 78.0;
const TOP: f64 = 44.0;
const LEGEND_WIDTH: f64 = 170.0;
/// Horizontal room per category on a bar chart, px.
const CATEGORY_PX: f64 = 14.0;
/// Longest legend or category text drawn, characters (longer is cut).
const MAX_TEXT: usize = 40;

/// Maps data values onto pixels along one axis.
#[derive(Debug, Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
    px_lo: f64,
    px_hi: f64,
}

impl Scale {
    fn at(&self, v: f64) -> f64 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let p = self.px_lo + t * (self.px_hi - self.px_lo);
        // Data far outside the range still lands on a finite pixel.
        p.clamp(-1.0e6, 1.0e6)
    }
}

/// The smallest and largest finite value, or `None` when there is none.
fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A range that is non-empty and finite in width.
fn widen(range: Option<(f64, f64)>) -> (f64, f64) {
    match range {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo > 1e-12 * (lo.abs() + hi.abs()).max(1e-300) => {
            if (hi - lo).is_finite() {
                (lo, hi)
            } else {
                (lo / 2.0, hi / 2.0)
            }
        }
        Some((lo, _)) => {
            let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            (lo - pad, lo + pad)
        }
    }
}

/// Tick step from {1, 2, 5} x 10^k giving about `target` intervals.
fn nice_step(lo: f64, hi: f64, target: f64) -> f64 {
    let raw = (hi - lo) / target;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm < 1.5 {
        1.0
    } else if norm < 3.5 {
        2.0
    } else if norm < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Ticks covering `[lo, hi]`, with the range snapped outward to them.
fn ticks(lo: f64, hi: f64) -> (f64, f64, Vec<f64>, usize) {
    let step = nice_step(lo, hi, 5.0);
    if !(step.is_finite() && step > 0.0) {
        return (lo, hi, vec![lo, hi], 2);
    }
    // A hair of tolerance: 100.000000001 % should not add a tick at 120.
    let first = (lo / step + 1e-9).floor();
    let last = (hi / step - 1e-9).ceil();
    let count = ((last - first) as usize).min(50);
    let values: Vec<f64> = (0..=count).map(|k| (first + k as f64) * step).collect();
    let decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
    let lo = values.first().copied().unwrap_or(lo);
    let hi = values.last().copied().unwrap_or(hi);
    (lo, hi, values, decimals)
}

fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // "-0" and "-0.0" read badly on an axis.
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// XML-escapes text for element content and attribute values.
pub(super) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn cut(text: &str) -> String {
    if text.chars().count() <= MAX_TEXT {
        text.to_string()
    } else {
        let mut s: String = text.chars().take(MAX_TEXT - 1).collect();
        s.push('…');
        s
    }
}

/// Pixel coordinate, two decimals.
fn px(v: f64) -> String {
    let v = if v.is_finite() { v } else { 0.0 };
    tick_label(v, 2)
}

pub(super) fn render(chart: &Chart) -> String {
    let categories = chart.x_categories.as_deref().unwrap_or(&[]);
    let has_bars = chart.series.iter().any(|s| s.kind == SeriesKind::Bars);
    let width = (LEFT + LEGEND_WIDTH + 40.0 + CATEGORY_PX * categories.len() as f64)
        .clamp(MIN_WIDTH, MAX_WIDTH);
    // Category labels: horizontal when short, else slanted, with room for
    // the longest (about 5.2 px of height per character at 60 degrees).
    let longest = categories
        .iter()
        .map(|c| cut(c).chars().count())
        .max()
        .unwrap_or(0);
    let slanted = longest > 3;
    let bottom = if categories.is_empty() || !slanted {
        64.0
    } else {
        56.0 + 5.2 * longest as f64
    };
    let height = HEIGHT - 64.0 + bottom;
    let plot_left = LEFT;
    let plot_right = width - LEGEND_WIDTH;
    let plot_top = TOP;
    let plot_bottom = height - bottom;

    // Ranges over finite data, markers and (for bars) zero.
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p[0]));
    let xs = xs.chain(chart.markers.iter().map(|m| m.x));
    let (x_lo, x_hi, x_ticks, x_dec) = if categories.is_empty() {
        let (lo, hi) = widen(finite_range(xs));
        ticks(lo, hi)
    } else {
        // Category k sits at x = k; half a slot of room either side.
        let n = categories.len() as f64;
        (-0.5, n - 0.5, Vec::new(), 0)
    };
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p[1]));
    let zero = if has_bars || chart.y_from_zero {
        Some(0.0)
    } else {
        None
    };
    let (y_lo, y_hi) = widen(finite_range(ys.chain(zero)));
    let (y_lo, y_hi, y_ticks, y_dec) = ticks(y_lo, y_hi);
    let sx = Scale {
        lo: x_lo,
        hi: x_hi,
        px_lo: plot_left,
        px_hi: plot_right,
    };
    let sy = Scale {
        lo: y_lo,
        hi: y_hi,
        px_lo: plot_bottom,
        px_hi: plot_top,
    };

    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\">",
        w = px(width),
        h = px(height)
    );
    let _ = writeln!(o, "<title>{}</title>", escape(&chart.title));
    let _ = writeln!(
        o,
        "<rect class=\"background\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n\
         <text class=\"title\" x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">{}</text>",
        px((plot_left + plot_right) / 2.0),
        escape(&chart.title),
        w = px(width),
        h = px(height)
    );

    // Axes, grid and ticks.
    o.push_str("<g class=\"axis y\">\n");
    for &t in &y_ticks {
        let y = px(sy.at(t));
        let _ = writeln!(
            o,
            "<line x1=\"{l}\" y1=\"{y}\" x2=\"{r}\" y2=\"{y}\" stroke=\"#e4e4e4\"/>\
             <text x=\"{tx}\" y=\"{y}\" dy=\"4\" text-anchor=\"end\">{label}</text>",
            l = px(plot_left),
            r = px(plot_right),
            tx = px(plot_left - 6.0),
            label = tick_label(t, y_dec)
        );
    }
    let _ = writeln!(
        o,
        "<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{b}\" stroke=\"#333333\"/>\n\
         <text class=\"axis-label\" transform=\"translate({lx} {my}) rotate(-90)\" text-anchor=\"middle\">{label}</text>\n</g>",
        l = px(plot_left),
        t = px(plot_top),
        b = px(plot_bottom),
        lx = px(22.0),
        my = px((plot_top + plot_bottom) / 2.0),
        label = escape(&chart.y_label)
    );
    o.push_str("<g class=\"axis x\">\n");
    for &t in &x_ticks {
        let x = px(sx.at(t));
        let _ = writeln!(
            o,
            "<line x1=\"{x}\" y1=\"{b}\" x2=\"{x}\" y2=\"{b5}\" stroke=\"#333333\"/>\
             <text x=\"{x}\" y=\"{ty}\" text-anchor=\"middle\">{label}</text>",
            b = px(plot_bottom),
            b5 = px(plot_bottom + 5.0),
            ty = px(plot_bottom + 18.0),
            label = tick_label(t, x_dec)
        );
    }
    for (k, name) in categories.iter().enumerate() {
        let x = px(sx.at(k as f64));
        if slanted {
            let ty = px(plot_bottom + 8.0);
            let _ = writeln!(
                o,
                "<text x=\"{x}\" y=\"{ty}\" transform=\"rotate(-60 {x} {ty})\" text-anchor=\"end\" \
                 font-size=\"10\">{}</text>",
                escape(&cut(name))
            );
        } else {
            let _ = writeln!(
                o,
                "<text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                px(plot_bottom + 18.0),
                escape(name)
            );
        }
    }
    let _ = writeln!(
        o,
        "<line x1=\"{l}\" y1=\"{b}\" x2=\"{r}\" y2=\"{b}\" stroke=\"#333333\"/>\n\
         <text class=\"axis-label\" x=\"{mx}\" y=\"{ly}\" text-anchor=\"middle\">{label}</text>\n</g>",
        l = px(plot_left),
        r = px(plot_right),
        b = px(plot_bottom),
        mx = px((plot_left + plot_right) / 2.0),
        ly = px(height - 14.0),
        label = escape(&chart.x_label)
    );

    // Series, one group each.
    let bar_series = chart
        .series
        .iter()
        .filter(|s| s.kind == SeriesKind::Bars)
        .count()
        .max(1);
    let slot = (sx.at(1.0) - sx.at(0.0)).abs() * 0.8;
    let mut bar_index = 0usize;
    for (k, s) in chart.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let _ = writeln!(
            o,
            "<g class=\"series {kind}\" data-name=\"{name}\">",
            kind = s.kind.class(),
            name = escape(&s.name)
        );
        match s.kind {
            SeriesKind::Line => {
                let mut d = String::new();
                let mut pen_down = false;
                for p in &s.points {
                    if !(p[0].is_finite() && p[1].is_finite()) {
                        // A gap in the data is a gap in the line.
                        pen_down = false;
                        continue;
                    }
                    let _ = write!(
                        d,
                        "{}{} {} ",
                        if pen_down { "L" } else { "M" },
                        px(sx.at(p[0])),
                        px(sy.at(p[1]))
                    );
                    pen_down = true;
                }
                let _ = writeln!(
                    o,
                    "<path d=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.8\"/>",
                    d.trim_end()
                );
            }
            SeriesKind::Points => {
                for p in s
                    .points
                    .iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                {
                    let _ = writeln!(
                        o,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{colour}\" fill-opacity=\"0.8\"/>",
                        px(sx.at(p[0])),
                        px(sy.at(p[1]))
                    );
                }
            }
            SeriesKind::Bars => {
                let w = slot / bar_series as f64;
                let base = sy.at(0.0_f64.clamp(y_lo, y_hi));
                for p in s
                    .points
                    .iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                {
                    let x = sx.at(p[0]) - slot / 2.0 + w * bar_index as f64;
                    let y = sy.at(p[1]);
                    let _ = writeln!(
                        o,
                        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{colour}\"/>",
                        px(x),
                        px(y.min(base)),
                        px(w),
                        px((y - base).abs())
                    );
                }
                bar_index += 1;
            }
        }
        o.push_str("</g>\n");
    }

    // Vertical markers (seams, the chosen period).
    if !chart.markers.is_empty() {
        o.push_str("<g class=\"markers\">\n");
        for m in chart.markers.iter().filter(|m| m.x.is_finite()) {
            let x = px(sx.at(m.x));
            let _ = writeln!(
                o,
                "<line class=\"marker\" x1=\"{x}\" y1=\"{t}\" x2=\"{x}\" y2=\"{b}\" stroke=\"#000000\" \
                 stroke-dasharray=\"4 3\"/><text x=\"{x}\" y=\"{ty}\" dx=\"3\" font-size=\"10\">{}</text>",
                escape(&cut(&m.label)),
                t = px(plot_top),
                b = px(plot_bottom),
                ty = px(plot_top + 10.0)
            );
        }
        o.push_str("</g>\n");
    }

    // Legend, one entry per series.
    o.push_str("<g class=\"legend\">\n");
    for (k, s) in chart.series.iter().enumerate() {
        let y = plot_top + 8.0 + 18.0 * k as f64;
        let x = plot_right + 16.0;
        let _ = writeln!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>\
             <text x=\"{}\" y=\"{}\">{}</text>",
            px(x),
            px(y - 10.0),
            PALETTE[k % PALETTE.len()],
            px(x + 18.0),
            px(y),
            escape(&cut(&s.name))
        );
    }
    o.push_str("</g>\n</svg>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_that_cover_the_range() {
        let (lo, hi, t, dec) = ticks(0.13, 9.7);
        assert_eq!((lo, hi), (0.0, 10.0));
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(dec, 0);
        let (_, _, t, dec) = ticks(-0.031, 0.042);
        assert_eq!(dec, 2);
        assert!(t.first().unwrap() <= &-0.031 && t.last().unwrap() >= &0.042);
        // Rounding noise above a round number does not add a tick.
        assert_eq!(ticks(0.0, 100.000_000_000_01).1, 100.0);
    }

    #[test]
    fn degenerate_and_empty_ranges_are_widened() {
        assert_eq!(widen(None), (0.0, 1.0));
        assert_eq!(widen(Some((0.0, 0.0))), (-1.0, 1.0));
        let (lo, hi) = widen(Some((50.0, 50.0)));
        assert!(lo < 50.0 && hi > 50.0);
        assert_eq!(
            finite_range([f64::NAN, 2.0, f64::INFINITY, -1.0].into_iter()),
            Some((-1.0, 2.0))
        );
    }

    #[test]
    fn negative_zero_tick_labels_read_as_zero() {
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(-1e-17, 2), "0.00");
        assert_eq!(tick_label(-2.5, 1), "-2.5");
    }

    #[test]
    fn escaping_covers_markup_and_control_characters() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>\u{1}"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt; "
        );
    }
}
