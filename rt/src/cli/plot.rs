//! Figures in the spirit of paper Fig. 5, 6 and 9: the object's spatial velocity and the
//! required wrench over time, each wrench component with its safe band shaded (the values
//! that component may take with the others held, Fig. 6), and the margin, with slip
//! instants marked; before (thin, light) and after (solid) a correction on one figure.
//! PNG or SVG by the file extension; the font is bundled (no system fontconfig).

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use slipguard::grasp::Gsfs;
use slipguard::io::InputError;
use slipguard::margin::MarginSeries;
use slipguard::predict::PredictedSeries;

/// One trajectory to draw.
pub struct Curve<'a> {
    /// Predictions.
    pub series: &'a PredictedSeries,
    /// Margins.
    pub margins: &'a MarginSeries,
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // Ubuntu Light (Ubuntu Font Licence), bundled by epaint_default_fonts.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

const NAMES: [&str; 12] = [
    "ωx (rad/s)",
    "ωy (rad/s)",
    "ωz (rad/s)",
    "vx (m/s)",
    "vy (m/s)",
    "vz (m/s)",
    "nx (N·m)",
    "ny (N·m)",
    "nz (N·m)",
    "fx (N)",
    "fy (N)",
    "fz (N)",
];

fn value(s: &PredictedSeries, i: usize, panel: usize) -> f64 {
    let p = &s.samples[i];
    if panel < 6 {
        p.state.velocity.to_array()[panel]
    } else {
        p.wrench.to_array()[panel - 6]
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    gsfs: &Gsfs,
    safety: Option<f64>,
    before: &Curve<'_>,
    after: Option<&Curve<'_>>,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 28)).map_err(e)?;
    let (grid, bottom) = root.split_vertically(root.dim_in_pixel().1 * 78 / 100);
    let panels = grid.split_evenly((4, 3));
    let main = after.unwrap_or(before);
    let t = &main.series.t;
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0).max(1e-9),
    );
    let slip_t: Vec<f64> = before
        .margins
        .violations
        .iter()
        .map(|v| v.worst_t)
        .collect();
    for (panel, area) in panels.iter().enumerate() {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for c in std::iter::once(before).chain(after) {
            for i in 0..c.series.samples.len() {
                let v = value(c.series, i, panel);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let pad = ((hi - lo) * 0.15).max(1e-3 * hi.abs().max(lo.abs()).max(1e-6));
        let (ylo, yhi) = (lo - pad, hi + pad);
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .caption(NAMES[panel], ("sans-serif", 16))
            .x_label_area_size(22)
            .y_label_area_size(52)
            .build_cartesian_2d(t0..t1, ylo..yhi)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_labels(5)
            .y_labels(4)
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(e)?;
        if panel >= 6 {
            // Safe band of this component along the shown trajectory (Fig. 6).
            let axis = panel - 6;
            let mut run: Vec<(f64, f64, f64)> = Vec::new();
            let mut flush = |run: &mut Vec<(f64, f64, f64)>| -> Result<(), String> {
                if run.len() > 1 {
                    let mut pts: Vec<(f64, f64)> = run.iter().map(|&(t, _, h)| (t, h)).collect();
                    pts.extend(run.iter().rev().map(|&(t, l, _)| (t, l)));
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            pts,
                            RGBColor(120, 200, 120).mix(0.35),
                        )))
                        .map_err(e)?;
                }
                run.clear();
                Ok(())
            };
            for (i, p) in main.series.samples.iter().enumerate() {
                match gsfs.safe_interval(&p.wrench, axis) {
                    Some((l, h)) => run.push((t[i], l.clamp(ylo, yhi), h.clamp(ylo, yhi))),
                    None => flush(&mut run)?,
                }
            }
            flush(&mut run)?;
        }
        if after.is_some() {
            let pts = (0..before.series.samples.len())
                .map(|i| (before.series.t[i], value(before.series, i, panel)));
            chart
                .draw_series(LineSeries::new(pts, RGBColor(200, 80, 80).stroke_width(1)))
                .map_err(e)?;
        }
        let pts = (0..main.series.samples.len()).map(|i| (t[i], value(main.series, i, panel)));
        chart
            .draw_series(LineSeries::new(pts, RGBColor(20, 60, 160).stroke_width(2)))
            .map_err(e)?;
        for &s in &slip_t {
            chart
                .draw_series(LineSeries::new([(s, ylo), (s, yhi)], RED.mix(0.6)))
                .map_err(e)?;
        }
    }
    // Margin.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for c in std::iter::once(before).chain(after) {
        for &m in &c.margins.margins {
            if m.is_finite() {
                lo = lo.min(m);
                hi = hi.max(m);
            }
        }
    }
    let hi = hi.max(0.0);
    let pad = ((hi - lo) * 0.1).max(1e-3);
    let mut chart = ChartBuilder::on(&bottom)
        .margin(6)
        .caption("margin (≤ 0 inside the GSFS; red: before, blue: after, dashed: −safety; red lines: predicted slip)", ("sans-serif", 16))
        .x_label_area_size(24)
        .y_label_area_size(52)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(LineSeries::new([(t0, 0.0), (t1, 0.0)], BLACK))
        .map_err(e)?;
    if let Some(s) = safety {
        chart
            .draw_series(DashedLineSeries::new(
                [(t0, -s), (t1, -s)],
                6,
                4,
                BLACK.into(),
            ))
            .map_err(e)?;
    }
    let m_pts = |c: &Curve<'_>| -> Vec<(f64, f64)> {
        c.series
            .t
            .iter()
            .zip(&c.margins.margins)
            .filter(|(_, m)| m.is_finite())
            .map(|(&t, &m)| (t, m))
            .collect()
    };
    if after.is_some() {
        chart
            .draw_series(LineSeries::new(
                m_pts(before),
                RGBColor(200, 80, 80).stroke_width(1),
            ))
            .map_err(e)?;
    }
    chart
        .draw_series(LineSeries::new(
            m_pts(main),
            RGBColor(20, 60, 160).stroke_width(2),
        ))
        .map_err(e)?;
    for &s in &slip_t {
        chart
            .draw_series(LineSeries::new(
                [(s, lo - pad), (s, hi + pad)],
                RED.mix(0.6),
            ))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes the figure to `path` (`.png` or `.svg`).
pub fn plot(
    path: &Path,
    gsfs: &Gsfs,
    safety: Option<f64>,
    before: &Curve<'_>,
    after: Option<&Curve<'_>>,
    title: &str,
) -> Result<(), InputError> {
    register_font();
    let size = (1800u32, 1400u32);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let res = match ext.as_deref() {
        Some("png") => draw(
            &BitMapBackend::new(path, size).into_drawing_area(),
            gsfs,
            safety,
            before,
            after,
            title,
        ),
        Some("svg") => draw(
            &SVGBackend::new(path, size).into_drawing_area(),
            gsfs,
            safety,
            before,
            after,
            title,
        ),
        _ => {
            return Err(InputError::field(
                path,
                None,
                "--plot",
                "expected a .png or .svg file name",
            ));
        }
    };
    res.map_err(|m| InputError::file(path, format!("cannot draw the figure: {m}")))
}
