//! The main job's pictures: a false-colour error image and two SVG plots.

use std::path::Path;

use glam::Vec3;
use plotters::prelude::*;
use rrf::TrainReport;
use rrf::rrf_scene::Image;

use crate::{CurvePoint, DemoReport, LabError};

/// A blue → cyan → green → yellow → red ramp of `t ∈ [0, 1]`.
fn ramp(t: f32) -> Vec3 {
    let stops = [
        Vec3::new(0.05, 0.05, 0.6),
        Vec3::new(0.0, 0.7, 0.9),
        Vec3::new(0.1, 0.8, 0.1),
        Vec3::new(0.95, 0.9, 0.0),
        Vec3::new(0.9, 0.05, 0.0),
    ];
    let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    stops[i].lerp(stops[i + 1], x - i as f32)
}

/// Per-pixel relative error `|a − r| / max(|r|, 1 % of the mean |r|)`
/// (luminance-free: the RGB norm), mapped to a colour ramp where `full`
/// (e.g. 0.5 for 50 %) and above are red; pixels outside `mask` are black.
/// The result holds display colours, to be written as PNG with exposure 1
/// (the sRGB encoding of the writer is undone here).
///
/// # Errors
/// [`LabError::Scene`] for images of different sizes.
pub(crate) fn false_colour(image: &Image, reference: &Image, mask: &[bool], full: f32) -> Result<Image, LabError> {
    let mean = reference.pixels().iter().map(|p| p.length()).sum::<f32>() / reference.pixels().len().max(1) as f32;
    let floor = 0.01 * mean.max(1e-12);
    let pixels = image
        .pixels()
        .iter()
        .zip(reference.pixels())
        .zip(mask)
        .map(|((a, r), &covered)| {
            if !covered {
                return Vec3::ZERO;
            }
            let e = (*a - *r).length() / r.length().max(floor);
            // The PNG writer applies the sRGB curve: pre-invert it so that the
            // ramp's display colours come out as designed.
            ramp(e / full).map(srgb_decode)
        })
        .collect();
    Ok(Image::from_pixels(image.width(), image.height(), pixels)?)
}

fn srgb_decode(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

fn plot_error(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Draws an SVG with `draw` and writes it atomically to `path`.
fn write_svg(path: &Path, draw: impl FnOnce(&mut String) -> Result<(), String>) -> Result<(), LabError> {
    let mut svg = String::new();
    draw(&mut svg).map_err(|reason| LabError::Plot { file: path.display().to_string(), reason })?;
    rrf::rrf_core::format::write_atomically(path, |f| std::io::Write::write_all(f, svg.as_bytes()))?;
    Ok(())
}

/// The path tracer's relative error against render time (log–log) as the
/// sample count doubles, with the RRF's (time, error) point.
pub(crate) fn error_against_time(report: &DemoReport, path: &Path) -> Result<(), LabError> {
    let Some(first) = report.held_out.first() else { return Ok(()) };
    let rrf = (first.rrf_indirect_seconds.max(1e-6), first.indirect_error.max(1e-6));
    let points =
        |c: &[CurvePoint]| -> Vec<(f64, f64)> { c.iter().map(|p| (p.seconds.max(1e-6), p.error.max(1e-6))).collect() };
    let (pts, conn) = (points(&report.curve), points(&report.curve_connected));
    let xs = pts.iter().chain(&conn).map(|p| p.0).chain([rrf.0]);
    let ys = pts.iter().chain(&conn).map(|p| p.1).chain([rrf.1]);
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    write_svg(path, |svg| {
        let root = SVGBackend::with_string(svg, (720, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Indirect light, {}: relative error against render time", first.name), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0 / 2.0..x1 * 2.0).log_scale(), (y0 / 2.0..y1 * 2.0).log_scale())
            .map_err(plot_error)?;
        chart.configure_mesh().x_desc("render time (s)").y_desc("relative L2 error").draw().map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), &BLUE))
            .map_err(plot_error)?
            .label("path tracer, spp doubling")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled()))).map_err(plot_error)?;
        let green = RGBColor(0, 140, 60);
        chart
            .draw_series(LineSeries::new(conn.iter().copied(), &green))
            .map_err(plot_error)?
            .label("path tracer with light connections")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green));
        chart.draw_series(conn.iter().map(|&p| Circle::new(p, 3, green.filled()))).map_err(plot_error)?;
        chart
            .draw_series(std::iter::once(Circle::new(rrf, 6, RED.filled())))
            .map_err(plot_error)?
            .label("RRF (G-buffer + network)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
        chart.configure_series_labels().border_style(BLACK).background_style(WHITE).draw().map_err(plot_error)?;
        root.present().map_err(plot_error)
    })
}

/// Every leaf's validation RMSE (normalised outputs) against its fit's
/// seconds.
pub(crate) fn training_trace(train: &TrainReport, path: &Path) -> Result<(), LabError> {
    let series: Vec<Vec<(f64, f64)>> = train
        .leaves
        .iter()
        .filter(|l| l.validation_samples > 0)
        .map(|l| {
            let n = (3 * l.validation_samples) as f64;
            l.trace
                .iter()
                .filter_map(|e| e.validation_cost.map(|v| (e.seconds.max(1e-4), (v / n).sqrt().max(1e-6))))
                .collect::<Vec<_>>()
        })
        .filter(|s| !s.is_empty())
        .collect();
    let all = series.iter().flatten();
    let (x1, y0, y1) =
        all.fold((1e-3f64, f64::INFINITY, 0.0f64), |(x1, y0, y1), &(x, y)| (x1.max(x), y0.min(y), y1.max(y)));
    let y0 = if y0.is_finite() { y0 } else { 1e-3 };
    write_svg(path, |svg| {
        let root = SVGBackend::with_string(svg, (720, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Training: validation error of each leaf's (first network's) fit", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((1e-4f64..x1 * 1.5).log_scale(), (y0 / 1.5..y1.max(y0 * 2.0) * 1.5).log_scale())
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("seconds of the leaf's fit")
            .y_desc("validation RMSE (normalised outputs)")
            .draw()
            .map_err(plot_error)?;
        for (i, s) in series.iter().enumerate() {
            let colour = Palette99::pick(i);
            chart.draw_series(LineSeries::new(s.iter().copied(), &colour)).map_err(plot_error)?;
        }
        root.present().map_err(plot_error)
    })
}
