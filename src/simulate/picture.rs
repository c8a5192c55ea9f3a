//! Pictures of a simulated run, as SVG (plotters' SVG backend): a time series of the
//! numeric variables with, for each input the controller does not see, the interval
//! its knowledge allows as a translucent band; or, for two chosen variables, the
//! trajectory in their plane. Values are drawn as doubles: a picture is for eyes, the
//! run itself was computed exactly.

use plotters::prelude::*;

use crate::ir::eval::Value;
use crate::ir::{Game, Rational, Sort, VarId};
use crate::smt::Extreme;

use super::Run;

/// The colour of variable number `index` in a picture (its knowledge band is the same
/// colour, translucent). Red is not among them: it marks unsafe states and the unsafe
/// region, and a red band would read as one. Twelve colours; a picture with more
/// numeric variables draws the later ones dashed (`dashed`), so no two look alike.
pub fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),  // blue
    RGBColor(255, 127, 14),  // orange
    RGBColor(44, 160, 44),   // green
    RGBColor(148, 103, 189), // purple
    RGBColor(140, 86, 75),   // brown
    RGBColor(227, 119, 194), // pink
    RGBColor(127, 127, 127), // grey
    RGBColor(188, 189, 34),  // olive
    RGBColor(23, 190, 207),  // cyan
    RGBColor(0, 0, 128),     // navy
    RGBColor(0, 128, 128),   // teal
    RGBColor(200, 150, 0),   // gold
];

/// Whether variable number `index` is drawn dashed (the palette's second round).
pub fn dashed(index: usize) -> bool {
    (index / PALETTE.len()) % 2 == 1
}

/// The width of the legend column, right of the plot, so that it never covers data.
const LEGEND_WIDTH: u32 = 300;

/// One row of a legend: what it samples, and its text.
enum Sample {
    Line(RGBColor, bool),
    Band(RGBColor),
    Region,
    Cross,
}

/// Draws a legend as a column of rows in its own area, beside the plot.
fn legend(area: &DrawingArea<SVGBackend, plotters::coord::Shift>, rows: &[(Sample, String)]) -> Result<(), String> {
    let style = ("sans-serif", 14).into_font().color(&BLACK);
    for (row, (sample, label)) in rows.iter().enumerate() {
        let y = 48 + 22 * row as i32;
        let (x0, x1) = (8, 36);
        match sample {
            Sample::Line(colour, false) => area.draw(&PathElement::new(vec![(x0, y), (x1, y)], colour.stroke_width(2))),
            Sample::Line(colour, true) => area
                .draw(&PathElement::new(vec![(x0, y), (x0 + 10, y)], colour.stroke_width(2)))
                .and_then(|()| area.draw(&PathElement::new(vec![(x0 + 18, y), (x1, y)], colour.stroke_width(2)))),
            Sample::Band(colour) => area.draw(&Rectangle::new([(x0, y - 6), (x1, y + 6)], colour.mix(0.2).filled())),
            Sample::Region => area.draw(&Rectangle::new([(x0, y - 6), (x1, y + 6)], RED.mix(0.15).filled())),
            Sample::Cross => area.draw(&Cross::new((x0 + 14, y), 6, RED.stroke_width(2))),
        }
        .map_err(|e| e.to_string())?;
        area.draw(&Text::new(label.clone(), (x1 + 8, y - 8), style.clone())).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn number(value: &Rational) -> f64 {
    value.to_f64().unwrap_or(0.0)
}

fn numeric(game: &Game, values: &[Value], var: VarId) -> Option<f64> {
    match (&values[var.0], game.var(var).sort) {
        (Value::Num(value), Sort::Int | Sort::Real) => Some(number(value)),
        _ => None,
    }
}

fn finite(extreme: &Extreme) -> Option<f64> {
    match extreme {
        Extreme::Unbounded => None,
        Extreme::Attained(value) | Extreme::Approached(value) => Some(number(value)),
    }
}

/// The time series of `vars` (all numeric variables when empty) as an SVG document.
pub fn time_series(game: &Game, run: &Run, vars: &[VarId], title: &str) -> Result<String, String> {
    let vars: Vec<VarId> = if vars.is_empty() {
        (0..game.variables.len())
            .map(VarId)
            .filter(|var| matches!(game.var(*var).sort, Sort::Int | Sort::Real))
            .collect()
    } else {
        vars.to_vec()
    };
    if run.steps.is_empty() {
        return Err("the run has no steps to draw".to_string());
    }
    // The vertical range: every value and every finite knowledge bound, with a margin;
    // an unbounded side of a band is drawn to the edge.
    let mut seen: Vec<f64> = Vec::new();
    for step in &run.steps {
        seen.extend(vars.iter().filter_map(|var| numeric(game, &step.values, *var)));
        for knowledge in step.knowledge.iter().filter(|k| vars.contains(&k.var)) {
            seen.extend(finite(&knowledge.low));
            seen.extend(finite(&knowledge.high));
        }
    }
    let (low, high) = seen.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    let (low, high) = if low.is_finite() { (low, high) } else { (0.0, 1.0) };
    let margin = ((high - low) * 0.1).max(0.5);
    let (bottom, top) = (low - margin, high + margin);
    let last = (run.steps.len() - 1).max(1) as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900 + LEGEND_WIDTH, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (plot, key) = root.split_horizontally(900);
        let mut rows: Vec<(Sample, String)> = Vec::new();
        let mut chart = ChartBuilder::on(&plot)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..last, bottom..top)
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc("step").draw().map_err(|e| e.to_string())?;
        for (index, var) in vars.iter().enumerate() {
            let colour = colour(index);
            // The band: per step, the knowledge interval of this input when it is hidden.
            let mut band: Vec<(f64, f64, f64)> = Vec::new();
            for (position, step) in run.steps.iter().enumerate() {
                if let Some(knowledge) = step.knowledge.iter().find(|k| k.var == *var) {
                    let lo = finite(&knowledge.low).unwrap_or(bottom).max(bottom);
                    let hi = finite(&knowledge.high).unwrap_or(top).min(top);
                    band.push((position as f64, lo, hi));
                }
            }
            for pair in band.windows(2) {
                let ((x0, lo0, hi0), (x1, lo1, hi1)) = (pair[0], pair[1]);
                if x1 - x0 > 1.0 {
                    continue;
                }
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        vec![(x0, lo0), (x1, lo1), (x1, hi1), (x0, hi0)],
                        colour.mix(0.2).filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            let points: Vec<(f64, f64)> = run
                .steps
                .iter()
                .enumerate()
                .filter_map(|(position, step)| Some((position as f64, numeric(game, &step.values, *var)?)))
                .collect();
            let name = game.var(*var).name.clone();
            let style = colour.stroke_width(2);
            if dashed(index) {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, style)).map_err(|e| e.to_string())?;
            } else {
                chart.draw_series(LineSeries::new(points, style)).map_err(|e| e.to_string())?;
            }
            rows.push((Sample::Line(colour, dashed(index)), name.clone()));
            if !band.is_empty() {
                rows.push((Sample::Band(colour), format!("{name}: what the controller knows")));
            }
        }
        let unsafe_steps: Vec<(f64, f64)> = run
            .steps
            .iter()
            .enumerate()
            .filter(|(_, step)| step.unsafe_state)
            .map(|(position, _)| (position as f64, top))
            .collect();
        chart
            .draw_series(unsafe_steps.into_iter().map(|point| Cross::new(point, 6, RED.stroke_width(2))))
            .map_err(|e| e.to_string())?;
        if run.steps.iter().any(|step| step.unsafe_state) {
            rows.push((Sample::Cross, "an unsafe state (at the top)".to_string()));
        }
        legend(&key, &rows)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// A half-plane `var >= c` (`above`) or `var <= c` of the unsafe set.
struct HalfPlane {
    var: VarId,
    bound: f64,
    above: bool,
}

/// The unsafe set as half-planes over `x` and `y`, where every spec is a disjunction
/// of comparisons of one of them with a constant (a box-shaped safe region, as in
/// the paper's examples); `None` otherwise, and then no region is drawn.
fn unsafe_half_planes(game: &Game, x: VarId, y: VarId) -> Option<Vec<HalfPlane>> {
    use crate::ir::{Comparison, Formula, Term, Time};
    fn disjuncts(formula: &Formula, out: &mut Vec<Formula>) {
        match formula {
            Formula::Or(parts) => parts.iter().for_each(|part| disjuncts(part, out)),
            other => out.push(other.clone()),
        }
    }
    let mut atoms = Vec::new();
    game.specs.iter().for_each(|spec| disjuncts(spec, &mut atoms));
    atoms
        .iter()
        .map(|atom| {
            let Formula::Compare(op, left, right) = atom else { return None };
            let (var, constant, op) = match (left, right) {
                (Term::Var(var, Time::Current), Term::Const(c)) => (*var, c, *op),
                (Term::Const(c), Term::Var(var, Time::Current)) => (
                    *var,
                    c,
                    match op {
                        Comparison::Lt => Comparison::Gt,
                        Comparison::Le => Comparison::Ge,
                        Comparison::Gt => Comparison::Lt,
                        Comparison::Ge => Comparison::Le,
                        other => *other,
                    },
                ),
                _ => return None,
            };
            if var != x && var != y {
                return None;
            }
            let above = match op {
                Comparison::Ge | Comparison::Gt => true,
                Comparison::Le | Comparison::Lt => false,
                Comparison::Eq | Comparison::Ne => return None,
            };
            Some(HalfPlane { var, bound: number(constant), above })
        })
        .collect()
}

/// The trajectory of the run in the plane of two numeric variables, as SVG; unsafe
/// states are red crosses, and the unsafe region is shaded where the specs are
/// comparisons of x or y with constants.
pub fn trajectory(game: &Game, run: &Run, x: VarId, y: VarId, title: &str) -> Result<String, String> {
    let points: Vec<(f64, f64, bool)> = run
        .steps
        .iter()
        .filter_map(|step| Some((numeric(game, &step.values, x)?, numeric(game, &step.values, y)?, step.unsafe_state)))
        .collect();
    if points.is_empty() {
        return Err(format!("`{}` and `{}` have no numeric values to draw", game.var(x).name, game.var(y).name));
    }
    let range = |values: Vec<f64>| {
        let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        let margin = ((hi - lo) * 0.1).max(0.5);
        (lo - margin)..(hi + margin)
    };
    let region = unsafe_half_planes(game, x, y).unwrap_or_default();
    let bounds = |var: VarId| region.iter().filter(move |h| h.var == var).map(|h| h.bound);
    let xs = range(points.iter().map(|p| p.0).chain(bounds(x)).collect());
    let ys = range(points.iter().map(|p| p.1).chain(bounds(y)).collect());
    let (x_range, y_range) = ((xs.start, xs.end), (ys.start, ys.end));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640 + LEGEND_WIDTH, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (plot, key) = root.split_horizontally(640);
        let mut chart = ChartBuilder::on(&plot)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(xs, ys)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(game.var(x).name.as_str())
            .y_desc(game.var(y).name.as_str())
            .draw()
            .map_err(|e| e.to_string())?;
        for half in &region {
            let ((x0, x1), (y0, y1)) = match (half.var == x, half.above) {
                (true, true) => ((half.bound, x_range.1), y_range),
                (true, false) => ((x_range.0, half.bound), y_range),
                (false, true) => (x_range, (half.bound, y_range.1)),
                (false, false) => (x_range, (y_range.0, half.bound)),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new([(x0, y0), (x1, y1)], RED.mix(0.15).filled())))
                .map_err(|e| e.to_string())?;
        }
        let colour = colour(0);
        chart
            .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(points.iter().filter(|p| !p.2).map(|p| Circle::new((p.0, p.1), 3, colour.filled())))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(points.iter().filter(|p| p.2).map(|p| Cross::new((p.0, p.1), 6, RED.stroke_width(2))))
            .map_err(|e| e.to_string())?;
        let mut rows =
            vec![(Sample::Line(colour, false), format!("the run in ({}, {})", game.var(x).name, game.var(y).name))];
        if !region.is_empty() {
            rows.push((Sample::Region, "unsafe states (the specification)".to_string()));
        }
        if points.iter().any(|p| p.2) {
            rows.push((Sample::Cross, "an unsafe state of the run".to_string()));
        }
        legend(&key, &rows)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No two variables of a picture look alike (up to two rounds of the palette,
    /// the second dashed), and none is red, the colour of unsafe states.
    #[test]
    fn variables_are_told_apart_and_none_is_red() {
        let looks: Vec<(RGBColor, bool)> = (0..2 * PALETTE.len()).map(|index| (colour(index), dashed(index))).collect();
        for (index, look) in looks.iter().enumerate() {
            assert!(!looks[..index].contains(look), "variable {index} looks like an earlier one");
            let RGBColor(r, g, b) = look.0;
            assert!(!(r > 180 && g < 90 && b < 90), "variable {index} is drawn red");
        }
    }
}
