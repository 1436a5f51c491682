//! The report's log–log plots of error against time (plotters, drawn into our own `image`
//! buffer; labels need a TrueType font read at run time, see [`load_font`]).

use std::path::Path;

/// One point of a plot: a method's curve, its setting along the curve, its time and error.
#[derive(Clone, Copy, Debug)]
pub struct PlotPoint<'a> {
    /// The curve it belongs to ("hybrid, 1/2", "SH N sweep", …).
    pub curve: &'a str,
    /// The setting along the curve (steps, N or bands): the point's label.
    pub param: u32,
    /// Time per frame, ms.
    pub time_ms: f64,
    /// Relative RMSE.
    pub rel_rmse: f64,
}

/// The plots' font: `CREPUSCULAR_FONT`, else DejaVu Sans where `fonts-dejavu-core` puts it;
/// `None` (with a line on stderr) when there is none, and the plots have no labels.
pub fn load_font() -> Option<Vec<u8>> {
    let path = std::env::var("CREPUSCULAR_FONT")
        .unwrap_or_else(|_| "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".into());
    match std::fs::read(&path) {
        Ok(bytes) => Some(bytes),
        Err(e) => {
            eprintln!(
                "report: no font at {path} ({e}); plots will have no labels (apt-get install fonts-dejavu-core, or set CREPUSCULAR_FONT)"
            );
            None
        }
    }
}

/// Draws `points` as `path` (PNG, 900×600): relative RMSE against time per frame, both
/// log-scaled, one coloured curve per distinct `curve` (its points joined in time order and
/// labelled with their `param`), titled `scene`. Points without the pass ("no volumetrics"),
/// with no time or with a non-positive or non-finite error are left out; with none left,
/// nothing is drawn.
pub fn plot(
    path: &Path,
    scene: &str,
    points: &[PlotPoint],
    font: Option<&[u8]>,
) -> Result<(), String> {
    use plotters::prelude::*;
    let (w, h) = (900u32, 600u32);
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    let data: Vec<&PlotPoint> = points
        .iter()
        .filter(|p| {
            p.curve != "no volumetrics"
                && p.time_ms > 0.0
                && p.rel_rmse > 0.0
                && p.rel_rmse.is_finite()
        })
        .collect();
    if data.is_empty() {
        return Ok(());
    }
    let (tmin, tmax) = data.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.time_ms), b.max(p.time_ms))
    });
    let (emin, emax) = data.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.rel_rmse), b.max(p.rel_rmse))
    });
    let has_font = font.is_some_and(|f| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            Box::leak(f.to_vec().into_boxed_slice()),
        )
        .is_ok()
    });
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut builder = ChartBuilder::on(&root);
        builder.margin(20);
        if has_font {
            builder
                .caption(
                    format!("{scene}: relative RMSE against time per frame"),
                    ("sans-serif", 22),
                )
                .x_label_area_size(45)
                .y_label_area_size(70);
        }
        let mut chart = builder
            .build_cartesian_2d(
                (tmin * 0.7..tmax * 1.4).log_scale(),
                (emin * 0.7..emax * 1.4).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        if has_font {
            chart
                .configure_mesh()
                .x_desc("time per frame (ms)")
                .y_desc("relative RMSE")
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .draw()
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .configure_mesh()
                .disable_x_mesh()
                .disable_y_mesh()
                .draw()
                .map_err(|e| e.to_string())?;
        }
        let mut curves: Vec<&str> = data.iter().map(|p| p.curve).collect();
        curves.sort();
        curves.dedup();
        for (k, curve) in curves.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let mut pts: Vec<(f64, f64, u32)> = data
                .iter()
                .filter(|p| p.curve == *curve)
                .map(|p| (p.time_ms, p.rel_rmse, p.param))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let series = chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
            if has_font {
                series.label(curve.to_string()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p.0, p.1), 4, colour.filled())),
                )
                .map_err(|e| e.to_string())?;
            if has_font {
                chart
                    .draw_series(pts.iter().map(|p| {
                        Text::new(
                            p.2.to_string(),
                            (p.0, p.1),
                            ("sans-serif", 13).into_font().color(&BLACK),
                        )
                    }))
                    .map_err(|e| e.to_string())?;
            }
        }
        if has_font {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    image::RgbImage::from_raw(w, h, buffer)
        .ok_or("plot buffer")?
        .save(path)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// A tick label: `v` to four significant digits, without trailing zeros (a log axis's
/// 0.30000000000000004 reads 0.3, its 600.0 reads 600).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let scale = 10f64.powi(3 - v.abs().log10().floor() as i32);
    format!("{}", (v * scale).round() / scale)
}
