//! The world picture (the paper's Figure 2): obstacles, destinations with their tolerance,
//! the pedestal sector, the workspace reachable without collision, and the arm at every
//! collision-free inverse-kinematic solution of each destination.

use std::f64::consts::PI;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::arm::world::{forward_kinematics, DESTINATIONS};
use crate::arm::{ArmParams, World};
use crate::rundir::atomic::write_with;
use crate::rundir::OutputError;

/// Writes the world picture (atomically) as PNG or SVG, chosen by the file's extension.
pub fn draw_world(arm: &ArmParams, world: &World, path: &Path) -> Result<(), OutputError> {
    let size = (900, 900);
    let svg = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    super::figures::register_font();
    write_with(path, |tmp| {
        if svg {
            draw(SVGBackend::new(tmp, size).into_drawing_area(), arm, world)
        } else {
            draw(BitMapBackend::new(tmp, size).into_drawing_area(), arm, world)
        }
    })
}

pub const DESTINATION_COLOURS: [RGBColor; DESTINATIONS] = [RGBColor(31, 119, 180), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, arm: &ArmParams, world: &World) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let reach = (arm.l1 + arm.l2) * 1.12;
    let mut chart = ChartBuilder::on(&root)
        .caption("cqlarm world (SPEC §1.4; the paper's Figure 2)", ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-reach..reach, -reach..reach)
        .map_err(e)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").light_line_style(WHITE).draw().map_err(e)?;

    // The workspace reachable without collision: end-effector points of a grid of free poses.
    let n = 240;
    let [lo1, hi1] = world.theta1_range;
    let [lo2, hi2] = world.theta2_range;
    let mut free = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let th1 = lo1 + (hi1 - lo1) * (i as f64 + 0.5) / n as f64;
            let th2 = lo2 + (hi2 - lo2) * (j as f64 + 0.5) / n as f64;
            if world.collision(arm, th1, th2).is_none() {
                let (_, p2) = forward_kinematics(arm, th1, th2);
                free.push((p2[0], p2[1]));
            }
        }
    }
    let workspace = RGBColor(200, 215, 235);
    chart
        .draw_series(free.iter().map(|&p| Circle::new(p, 1, workspace.filled())))
        .map_err(e)?
        .label("reachable without collision")
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, workspace.filled()));

    scene(&mut chart, arm, world, true)?;

    // The arm at every free inverse-kinematic solution of each destination.
    for (k, &d) in world.destinations.iter().enumerate() {
        let colour = DESTINATION_COLOURS[k];
        for [th1, th2] in world.free_ik_solutions(arm, d) {
            let (p1, p2) = forward_kinematics(arm, th1, th2);
            let pose = vec![(0.0, 0.0), (p1[0], p1[1]), (p2[0], p2[1])];
            chart.draw_series(std::iter::once(PathElement::new(pose, colour.mix(0.8).stroke_width(5)))).map_err(e)?;
            chart.draw_series(std::iter::once(Circle::new((p1[0], p1[1]), 4, BLACK.filled()))).map_err(e)?;
        }
    }
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 6, BLACK.filled()))).map_err(e)?;

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// The chart type of the world's pictures: metres on both axes.
pub type WorldChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A polygon approximating the circle of centre `c` and radius `r`.
fn circle(c: [f64; 2], r: f64) -> Vec<(f64, f64)> {
    (0..64)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 64.0;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

/// The static scene on a chart in metres: the pedestal sector, half-planes, obstacles, and
/// the destinations with their tolerance and names (with legend entries if `legend`).
pub fn scene<DB: DrawingBackend>(chart: &mut WorldChart<DB>, arm: &ArmParams, world: &World, legend: bool) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let [lo1, hi1] = world.theta1_range;
    // The pedestal: the sector of link 1 excluded around straight down.
    let pedestal = RGBColor(120, 120, 120);
    let wedge: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
        .chain((0..=32).map(|k| {
            let a = hi1 - 2.0 * PI + (lo1 - (hi1 - 2.0 * PI)) * k as f64 / 32.0;
            (arm.l1 * 0.6 * a.sin(), -arm.l1 * 0.6 * a.cos())
        }))
        .collect();
    let drawn = chart.draw_series(std::iter::once(Polygon::new(wedge, pedestal.mix(0.6).filled()))).map_err(e)?;
    if legend {
        drawn.label("pedestal (θ1 excluded)").legend(move |(x, y)| Rectangle::new([(x + 4, y - 5), (x + 16, y + 5)], pedestal.filled()));
    }
    // Half-planes, clipped to the view.
    for hp in &world.half_planes {
        let [nx, ny] = hp.normal;
        let (tx, ty) = (-ny, nx);
        let base = (nx * hp.offset, ny * hp.offset);
        let big = 10.0;
        let corners = vec![
            (base.0 + big * tx, base.1 + big * ty),
            (base.0 - big * tx, base.1 - big * ty),
            (base.0 - big * tx - big * nx, base.1 - big * ty - big * ny),
            (base.0 + big * tx - big * nx, base.1 + big * ty - big * ny),
        ];
        chart.draw_series(std::iter::once(Polygon::new(corners, RGBColor(160, 82, 45).mix(0.5).filled()))).map_err(e)?;
    }
    // Obstacles, drawn to scale.
    let obstacle = RGBColor(214, 39, 40);
    let drawn = chart
        .draw_series(world.circles.iter().map(|c| Polygon::new(circle(c.center, c.radius), obstacle.mix(0.75).filled())))
        .map_err(e)?;
    if legend {
        drawn.label("obstacle").legend(move |(x, y)| Circle::new((x + 10, y), 6, obstacle.filled()));
    }
    for (k, &d) in world.destinations.iter().enumerate() {
        let colour = DESTINATION_COLOURS[k];
        let drawn = chart.draw_series(std::iter::once(Polygon::new(circle(d, world.tolerance), colour.mix(0.9).filled()))).map_err(e)?;
        if legend {
            drawn
                .label(format!("D{} ({:.2}, {:.2}), r = {} m", k + 1, d[0], d[1], world.tolerance))
                .legend(move |(x, y)| Circle::new((x + 10, y), 6, colour.filled()));
        }
        chart.draw_series(std::iter::once(Text::new(format!("D{}", k + 1), (d[0] + 0.07, d[1] + 0.07), ("sans-serif", 20)))).map_err(e)?;
    }
    Ok(())
}
