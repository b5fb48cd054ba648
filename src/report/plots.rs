//! SVG plots (plotters): box plots, scatter plots and line plots, each with a title, axis
//! labels with units and a legend, returned as SVG text (the CLI writes the files).

use plotters::prelude::*;

/// Plot size in pixels.
const SIZE: (u32, u32) = (900, 560);

/// A plotting failure (a plotters drawing error, reported as text).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot draw plot `{title}`: {message}")]
pub struct PlotError {
    pub title: String,
    pub message: String,
}

fn err(title: &str) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError {
        title: title.to_string(),
        message,
    }
}

/// The colour of series `i` (a fixed palette, so plots are stable).
fn colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    PALETTE[i % PALETTE.len()]
}

fn finite(values: &[f64]) -> impl Iterator<Item = f64> + '_ {
    values.iter().copied().filter(|v| v.is_finite())
}

/// Bounds of all finite values, widened so a flat series still has a visible range.
fn bounds(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if log && v <= 0.0 {
            continue;
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-9);
        (lo - pad, hi + pad)
    }
}

/// Box plots, one box per group, on a log y axis when `log` (non-positive values are then
/// left out).
///
/// NOTE: Tukey boxes from [`crate::stats::box_stats`] (quartiles of type 7, whiskers at the
/// most extreme value within 1.5 IQR, the rest drawn as outliers), so the plot shows the same
/// numbers as the report's tables.
pub fn box_plot(
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<f64>)],
    log: bool,
) -> Result<String, PlotError> {
    let e = err(title);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
        let (lo, hi) = bounds(groups.iter().flat_map(|(_, v)| finite(v)), log);
        // Head room for the legend (one line per group) above the tallest box.
        let share = (1.0 - 0.035 * groups.len() as f64).clamp(0.55, 0.9);
        let hi = if log {
            lo * (hi / lo).powf(1.0 / share)
        } else {
            lo + (hi - lo) / share
        };
        let n = groups.len().max(1);
        let labels: Vec<String> = groups.iter().map(|(n, _)| n.clone()).collect();
        let x_fmt = |x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 {
                labels.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let x_range = -0.5..n as f64 - 0.5;
        macro_rules! draw {
            ($y:expr) => {{
                let mut chart = ChartBuilder::on(&root)
                    .caption(title, ("sans-serif", 22))
                    .margin(16)
                    .x_label_area_size(60)
                    .y_label_area_size(70)
                    .build_cartesian_2d(x_range.clone(), $y)
                    .map_err(|x| e(x.to_string()))?;
                chart
                    .configure_mesh()
                    .x_desc("condition")
                    .y_desc(y_label)
                    .x_labels(n)
                    .x_label_formatter(&x_fmt)
                    .disable_x_mesh()
                    .draw()
                    .map_err(|x| e(x.to_string()))?;
                for (i, (name, values)) in groups.iter().enumerate() {
                    let vals: Vec<f64> = finite(values).filter(|v| !log || *v > 0.0).collect();
                    let Ok(b) = crate::stats::box_stats(&vals) else {
                        continue;
                    };
                    let c = colour(i);
                    let x = i as f64;
                    let (w, cap) = (0.2, 0.08);
                    let line = |p: Vec<(f64, f64)>| PathElement::new(p, c.stroke_width(2));
                    let shapes = vec![
                        line(vec![(x, b.whisker_lo), (x, b.q1)]),
                        line(vec![(x, b.q3), (x, b.whisker_hi)]),
                        line(vec![(x - cap, b.whisker_lo), (x + cap, b.whisker_lo)]),
                        line(vec![(x - cap, b.whisker_hi), (x + cap, b.whisker_hi)]),
                        line(vec![
                            (x - w, b.q1),
                            (x + w, b.q1),
                            (x + w, b.q3),
                            (x - w, b.q3),
                            (x - w, b.q1),
                        ]),
                        PathElement::new(
                            vec![(x - w, b.median), (x + w, b.median)],
                            c.stroke_width(4),
                        ),
                    ];
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x - w, b.q1), (x + w, b.q3)],
                            c.mix(0.15).filled(),
                        )))
                        .map_err(|x| e(x.to_string()))?
                        .label(format!(
                            "{name} (n = {}, median {:.1})",
                            vals.len(),
                            b.median
                        ))
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled())
                        });
                    chart.draw_series(shapes).map_err(|x| e(x.to_string()))?;
                    chart
                        .draw_series(
                            b.outliers
                                .iter()
                                .map(|&o| Circle::new((x, o), 2, c.stroke_width(1))),
                        )
                        .map_err(|x| e(x.to_string()))?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(|x| e(x.to_string()))?;
            }};
        }
        if log {
            draw!((lo..hi).log_scale());
        } else {
            draw!(lo..hi);
        }
        root.present().map_err(|x| e(x.to_string()))?;
    }
    Ok(svg)
}

/// Points of one or more series.
pub fn scatter(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<String, PlotError> {
    xy_plot(title, x_label, y_label, series, false)
}

/// Lines (with markers) of one or more series.
pub fn line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<String, PlotError> {
    xy_plot(title, x_label, y_label, series, true)
}

fn xy_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
    lines: bool,
) -> Result<String, PlotError> {
    let e = err(title);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
        let ok = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let (x0, x1) = bounds(
            series
                .iter()
                .flat_map(|(_, p)| p.iter().filter(ok).map(|p| p.0)),
            false,
        );
        let (y0, y1) = bounds(
            series
                .iter()
                .flat_map(|(_, p)| p.iter().filter(ok).map(|p| p.1)),
            false,
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(x.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()
            .map_err(|x| e(x.to_string()))?;
        for (i, (name, points)) in series.iter().enumerate() {
            let c = colour(i);
            let pts: Vec<(f64, f64)> = points.iter().filter(ok).copied().collect();
            if lines {
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|x| e(x.to_string()))?;
            }
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|x| e(x.to_string()))?
                .label(name.clone())
                .legend(move |(x, y)| Circle::new((x + 6, y), 4, c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|x| e(x.to_string()))?;
        root.present().map_err(|x| e(x.to_string()))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_plot_has_title_labels_and_legend() {
        let groups = vec![
            ("prior".to_string(), vec![10.0, 20.0, 30.0, 400.0]),
            ("none".to_string(), vec![50.0, 60.0, 900.0]),
        ];
        let svg = box_plot("search time", "search time (s)", &groups, true).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..50]);
        for needle in [
            "search time (s)",
            "prior (n = 4,",
            "none (n = 3,",
            "condition",
        ] {
            assert!(svg.contains(needle), "missing {needle}");
        }
    }

    #[test]
    fn empty_and_flat_series_do_not_fail() {
        assert!(box_plot("t", "y", &[], true).is_ok());
        assert!(box_plot("t", "y", &[("a".into(), vec![5.0, 5.0])], false).is_ok());
        assert!(line_plot("t", "x", "y", &[("a".into(), vec![(1.0, 2.0)])]).is_ok());
        assert!(scatter("t", "x", "y", &[("a".into(), vec![(f64::NAN, 2.0)])]).is_ok());
    }
}
