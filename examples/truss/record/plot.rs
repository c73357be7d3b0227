//! `profile.png`: the analogue of the paper's Fig. 6.

use std::path::Path;

use plotters::prelude::*;

/// One body's speed and commanded acceleration at one recorded step.
pub struct Sample<'a> {
    pub t: f64,
    pub body: &'a str,
    pub speed: f32,
    pub accel: f32,
}

const FONT: &[u8] = include_bytes!("../../../assets/fonts/FiraMono-subset.ttf");

/// Per body, speed and commanded acceleration against time on a log scale, showing the
/// acceleration–coast–braking profile.
pub fn profile(
    samples: &[Sample],
    duration: f32,
    path: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "could not load the plot font")?;
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(450);
    let mut names: Vec<&str> = Vec::new();
    for sample in samples {
        if !names.contains(&sample.body) {
            names.push(sample.body);
        }
    }
    let floor = 1e-6f64;
    let speed: fn(&Sample) -> f32 = |s| s.speed;
    let accel: fn(&Sample) -> f32 = |s| s.accel;
    let panels = [
        (&top, "speed (m/s)", "Speed", speed),
        (
            &bottom,
            "commanded acceleration (m/s^2)",
            "Commanded acceleration",
            accel,
        ),
    ];
    for (area, label, title, value) in panels {
        let value = |s: &Sample| f64::from(value(s)).max(floor);
        let top_value = samples.iter().map(value).fold(floor, f64::max) * 2.0;
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..f64::from(duration), (floor..top_value).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(label)
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, name) in names.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    samples
                        .iter()
                        .filter(|s| s.body == *name)
                        .map(|s| (s.t, value(s))),
                    color.stroke_width(2),
                ))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}
