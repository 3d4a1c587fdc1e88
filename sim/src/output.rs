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
