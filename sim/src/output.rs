//! Output of a run as bytes: the CSV of its samples and an SVG plot of angles and ground track.
//! Writing them (whole files or nothing) is the caller's: the `unicycle` command uses
//! `unicycle_derive::output::write_atomic`.

use plotters::prelude::*;

use crate::Error;

/// A table of samples: a header and one row of numbers per sample.
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// The CSV text (`{:e}`-free shortest round-trip formatting of each f64).
    pub fn csv(&self) -> Result<Vec<u8>, Error> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let e = |e: csv::Error| Error::Input(format!("csv: {e}"));
        w.write_record(&self.header).map_err(e)?;
        for r in &self.rows {
            w.write_record(r.iter().map(|v| v.to_string())).map_err(e)?;
        }
        w.into_inner()
            .map_err(|err| Error::Input(format!("csv: {err}")))
    }
}

/// An SVG with the angles over time (left) and the ground track `x, y` (right).
pub fn plot(table: &Table, angles: &[&str], title: &str) -> Result<String, Error> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 420)).into_drawing_area();
        let e = |e: &dyn std::fmt::Display| Error::Input(format!("plot: {e}"));
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (left, right) = root.split_horizontally(600);
        let t = table.column("t").unwrap_or_default();
        let t_end = t.last().copied().unwrap_or(1.0).max(1e-9);
        let series: Vec<(String, Vec<f64>)> = angles
            .iter()
            .filter_map(|a| table.column(a).map(|c| (a.to_string(), c)))
            .collect();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, c) in &series {
            for v in c {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) || hi - lo < 1e-9 {
            lo -= 1.0;
            hi += 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let mut chart = ChartBuilder::on(&left)
            .caption(format!("{title}: angles [rad]"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .draw()
            .map_err(|x| e(&x))?;
        for (k, (name, c)) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(c.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(|x| e(&x))?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;

        let xs = table.column("x").unwrap_or_default();
        let ys = table.column("y").unwrap_or_default();
        let span = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() {
                (lo, hi)
            } else {
                (0.0, 0.0)
            }
        };
        let ((x0, x1), (y0, y1)) = (span(&xs), span(&ys));
        let half = 0.5 * (x1 - x0).max(y1 - y0).max(0.1) * 1.1;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut track = ChartBuilder::on(&right)
            .caption("ground track", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))
            .map_err(|x| e(&x))?;
        track
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .draw()
            .map_err(|x| e(&x))?;
        track
            .draw_series(LineSeries::new(
                xs.iter().copied().zip(ys.iter().copied()),
                BLUE.stroke_width(2),
            ))
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// The eigenvalues of a [`Sweep`](crate::sweep::Sweep) against the varied value, in the form
/// of Meijaard et al.'s Fig. 3: real parts solid, imaginary parts (positive ones) dashed, the
/// zero line, stable ranges shaded, each crossing marked and labelled; structural zeros are
/// one line at zero, named once in the legend.
pub fn sweep_plot(s: &crate::sweep::Sweep, title: &str) -> Result<String, Error> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        let e = |e: &dyn std::fmt::Display| Error::Input(format!("plot: {e}"));
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (x0, x1) = match (s.values.first(), s.values.last()) {
            (Some(a), Some(b)) if a != b => (a.min(*b), a.max(*b)),
            (Some(a), _) => (a - 1.0, a + 1.0),
            _ => (0.0, 1.0),
        };
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for ev in &s.eigenvalues {
            for (re, im) in ev {
                lo = lo.min(*re).min(-im.abs());
                hi = hi.max(*re).max(im.abs());
            }
        }
        // Keep the interesting band readable: fast modes beyond 4x the median magnitude leave
        // the plot.
        let mut mags: Vec<f64> = s
            .eigenvalues
            .iter()
            .flatten()
            .map(|(r, i)| r.abs().max(i.abs()))
            .filter(|m| *m > 0.0)
            .collect();
        mags.sort_by(f64::total_cmp);
        if let Some(med) = mags.get(mags.len() / 2) {
            let cap = (4.0 * med).max(1.0);
            lo = lo.max(-cap);
            hi = hi.min(cap);
        }
        if hi - lo < 1e-9 {
            lo -= 1.0;
            hi += 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title}: eigenvalues against {}", s.vary),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, lo..hi)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(s.vary.as_str())
            .y_desc("eigenvalue [1/s]: Re solid, Im dashed")
            .draw()
            .map_err(|x| e(&x))?;
        let shade = RGBColor(200, 235, 200).mix(0.6);
        for (k, (a, b)) in s.stable.iter().enumerate() {
            let r = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(*a, lo), (*b, hi)],
                    shade.filled(),
                )))
                .map_err(|x| e(&x))?;
            if k == 0 {
                r.label("stable").legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.filled())
                });
            }
        }
        let zero_label = if s.structural.is_empty() {
            "zero".to_string()
        } else {
            format!("zero (structural: {})", s.structural.join(", "))
        };
        chart
            .draw_series(LineSeries::new(
                [(x0, 0.0), (x1, 0.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(|x| e(&x))?
            .label(zero_label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        let branches = s.eigenvalues.first().map_or(0, Vec::len);
        // A branch's pieces inside the plotted band (fast modes leave it rather than being
        // drawn flat along its edge).
        let runs = |k: usize, f: &dyn Fn((f64, f64)) -> f64| -> Vec<Vec<(f64, f64)>> {
            let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (v, ev) in s.values.iter().zip(&s.eigenvalues) {
                match ev.get(k).map(|x| f(*x)) {
                    Some(y) if (lo..=hi).contains(&y) => out.last_mut().unwrap().push((*v, y)),
                    _ => out.push(Vec::new()),
                }
            }
            out.retain(|r| r.len() > 1);
            out
        };
        for k in 0..branches {
            let color = Palette99::pick(k).to_rgba();
            for run in runs(k, &|x| x.0) {
                chart
                    .draw_series(LineSeries::new(run, color.stroke_width(2)))
                    .map_err(|x| e(&x))?;
            }
            // Imaginary parts: one dashed line per conjugate pair (the positive member).
            for run in runs(k, &|x| x.1) {
                if run.iter().any(|(_, y)| *y > 0.0) && run.iter().all(|(_, y)| *y >= 0.0) {
                    chart
                        .draw_series(DashedLineSeries::new(run, 6, 4, color.stroke_width(1)))
                        .map_err(|x| e(&x))?;
                }
            }
        }
        for c in &s.crossings {
            chart
                .draw_series(DashedLineSeries::new(
                    [(c.value, lo), (c.value, hi)],
                    3,
                    3,
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (c.value, 0.0),
                    4,
                    BLACK.filled(),
                )))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{} {:.6}", c.kind.name(), c.value),
                    (c.value, hi - 0.04 * (hi - lo)),
                    ("sans-serif", 14),
                )))
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}
