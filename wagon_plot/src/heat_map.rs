//! The picture of a study over two swept quantities: a figure on a grid of their values, one
//! cell per pair, coloured on a scale and labelled with its value.

use std::path::Path;

use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use crate::error::PlotError;
use crate::plot::{ensure_font, font, write_png, FONT_FAMILY, HEIGHT, WIDTH};

/// A figure over a grid: `values[j][i]` at `x[i]`, `y[j]`; NaN where the grid has no value (a
/// failed run), drawn as an empty cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub values: &'a [Vec<f64>],
}

/// Width of the colour bar's area at the right, px.
const SCALE_AREA: u32 = 190;

/// Draws the grid as a [`WIDTH`]×[`HEIGHT`] PNG at `path`: the cells evenly spaced in the order
/// of the values (ticks name them), coloured on the viridis scale from the lowest value to the
/// highest, each labelled with its value; a colour bar with `value_label` at the right. The
/// labels should carry units.
///
/// # Errors
/// [`PlotError::EmptySeries`] for an axis without values or a grid without a finite value,
/// [`PlotError::LengthMismatch`] for a row of the wrong length or a wrong number of rows,
/// [`PlotError::NonFinite`] for an axis value that is not finite; [`PlotError::Write`] if the
/// file cannot be written.
pub fn heat_map(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    value_label: &str,
    grid: &Grid<'_>,
) -> Result<(), PlotError> {
    let range = check(path, grid)?;
    ensure_font(path)?;
    let draw_error = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let (nx, ny) = (grid.x.len(), grid.y.len());
    let span = range.1 - range.0;
    let shade = |v: f64| {
        let h = if span > 0.0 {
            (v - range.0) / span
        } else {
            0.5
        };
        ViridisRGB::get_color(h)
    };
    let mut buffer = vec![0u8; WIDTH as usize * HEIGHT as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let root = root
            .titled(
                title,
                FontDesc::new(FontFamily::Name(FONT_FAMILY), 30.0, FontStyle::Bold),
            )
            .map_err(|e| draw_error(&e))?;
        let (cells, scale) = root.split_horizontally(WIDTH - SCALE_AREA);
        let mut chart = ChartBuilder::on(&cells)
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(110)
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(|e| draw_error(&e))?;
        let tick = |values: &[f64], v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) if *i < values.len() => format!("{}", values[*i]),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&|v| tick(grid.x, v))
            .y_label_formatter(&|v| tick(grid.y, v))
            .axis_desc_style(font(22))
            .label_style(font(18))
            .draw()
            .map_err(|e| draw_error(&e))?;
        let cell_font_size = if nx.max(ny) > 8 { 13 } else { 18 };
        for (j, row) in grid.values.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let corners = [
                    (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                    (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
                ];
                if !v.is_finite() {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            corners,
                            RGBColor(200, 200, 200).stroke_width(1),
                        )))
                        .map_err(|e| draw_error(&e))?;
                    continue;
                }
                let color = shade(v);
                chart
                    .draw_series(std::iter::once(Rectangle::new(corners, color.filled())))
                    .map_err(|e| draw_error(&e))?;
                // Dark text on the light end of the scale, white on the dark end.
                let light = 0.299 * f64::from(color.0)
                    + 0.587 * f64::from(color.1)
                    + 0.114 * f64::from(color.2)
                    > 140.0;
                let text_color = if light { BLACK } else { WHITE };
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{v:.3}"),
                        (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                        font(cell_font_size)
                            .color(&text_color)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    )))
                    .map_err(|e| draw_error(&e))?;
            }
        }
        let (low, high) = if span > 0.0 {
            range
        } else {
            (range.0 - 0.5, range.0 + 0.5)
        };
        let mut bar = ChartBuilder::on(&scale)
            .margin_top(20)
            .margin_bottom(80)
            .margin_right(10)
            .y_label_area_size(100)
            .build_cartesian_2d(0.0..1.0, low..high)
            .map_err(|e| draw_error(&e))?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(value_label)
            .axis_desc_style(font(18))
            .label_style(font(16))
            .draw()
            .map_err(|e| draw_error(&e))?;
        let steps = 100;
        bar.draw_series((0..steps).map(|k| {
            let a = low + (high - low) * k as f64 / steps as f64;
            let b = low + (high - low) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], shade(0.5 * (a + b)).filled())
        }))
        .map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    write_png(path, &buffer)
}

/// The grid's shape and values checked; the range of its finite values.
fn check(path: &Path, grid: &Grid<'_>) -> Result<(f64, f64), PlotError> {
    for (name, axis) in [("x", grid.x), ("y", grid.y)] {
        if axis.is_empty() {
            return Err(PlotError::EmptySeries {
                path: path.to_owned(),
                label: format!("{name} axis"),
                what: "values",
            });
        }
        if let Some(index) = axis.iter().position(|v| !v.is_finite()) {
            return Err(PlotError::NonFinite {
                path: path.to_owned(),
                label: format!("{name} axis"),
                what: name,
                index,
                value: axis[index],
            });
        }
    }
    if grid.values.len() != grid.y.len() {
        return Err(PlotError::LengthMismatch {
            path: path.to_owned(),
            label: "grid".to_owned(),
            x_name: "y",
            x_len: grid.y.len(),
            y_name: "row",
            y_len: grid.values.len(),
        });
    }
    let mut range = (f64::INFINITY, f64::NEG_INFINITY);
    for (j, row) in grid.values.iter().enumerate() {
        if row.len() != grid.x.len() {
            return Err(PlotError::LengthMismatch {
                path: path.to_owned(),
                label: format!("row {j}"),
                x_name: "x",
                x_len: grid.x.len(),
                y_name: "cell",
                y_len: row.len(),
            });
        }
        for &v in row.iter().filter(|v| v.is_finite()) {
            range = (range.0.min(v), range.1.max(v));
        }
    }
    if range.0 > range.1 {
        return Err(PlotError::EmptySeries {
            path: path.to_owned(),
            label: "grid".to_owned(),
            what: "finite values",
        });
    }
    Ok(range)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unusable_grids_are_refused_naming_what_is_wrong() {
        let path = Path::new("heat.png");
        let rows = vec![vec![1.0, 2.0], vec![3.0, 4.0]];
        let good = Grid {
            x: &[10.0, 20.0],
            y: &[1.0, 2.0],
            values: &rows,
        };
        let refused = |grid: Grid<'_>| heat_map(path, "t", "x", "y", "v", &grid).unwrap_err();
        let short_row = vec![vec![1.0, 2.0], vec![3.0]];
        let e = refused(Grid {
            values: &short_row,
            ..good
        });
        assert!(
            e.to_string()
                .contains("`row 1` has 2 x values but 1 cell values"),
            "{e}"
        );
        let e = refused(Grid { y: &[1.0], ..good });
        assert!(matches!(e, PlotError::LengthMismatch { .. }), "{e}");
        let e = refused(Grid { x: &[], ..good });
        assert!(e.to_string().contains("x axis"), "{e}");
        let nan = vec![vec![f64::NAN; 2]; 2];
        let e = refused(Grid {
            values: &nan,
            ..good
        });
        assert!(e.to_string().contains("no finite values"), "{e}");
        assert!(!path.exists());
    }

    #[test]
    fn each_cell_is_coloured_by_its_value() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("heat.png");
        // The lowest value in the lower-left cell, the highest in the upper-right, a gap.
        let rows = vec![vec![0.0, 1.0, f64::NAN], vec![1.0, 2.0, 3.0]];
        heat_map(
            &path,
            "t",
            "x (m/s)",
            "y",
            "Wb (m/s²)",
            &Grid {
                x: &[10.0, 20.0, 30.0],
                y: &[1.0, 2.0],
                values: &rows,
            },
        )
        .unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        let at = |x: u32, y: u32| {
            let k = 3 * (y * info.width + x) as usize;
            RGBColor(pixels[k], pixels[k + 1], pixels[k + 2])
        };
        let (low, high) = (ViridisRGB::get_color(0.0), ViridisRGB::get_color(1.0));
        let count = |c: RGBColor| {
            (0..info.height)
                .flat_map(|y| (0..info.width).map(move |x| (x, y)))
                .filter(|&(x, y)| at(x, y) == c)
                .count()
        };
        // Both ends of the scale fill a cell's worth of pixels (less its label).
        assert!(
            count(low) > 10_000 && count(high) > 10_000,
            "{} {}",
            count(low),
            count(high)
        );
    }
}
