//! Figs. 6-7 as SVG heatmaps, written with sheave's one SVG writer (`sheave-plot`).

use sheave_control::closed_loop::GridPoseResult;
use sheave_plot::{Prec, Svg};

/// Numbers in the shortest round-trip form.
const S: Prec = Prec::Shortest;

/// Viridis, sampled at 9 points (matplotlib's table), linearly interpolated.
fn colour(v: f64) -> String {
    const C: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let x = v.clamp(0.0, 1.0) * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let c: Vec<u8> = (0..3)
        .map(|k| (C[i][k] + f * (C[i + 1][k] - C[i][k])).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The values on the grid: sorted unique x and y, and the value at each (x, y).
fn grid_values(
    res: &[GridPoseResult],
    f: &dyn Fn(&GridPoseResult) -> f64,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let mut xs: Vec<f64> = res.iter().map(|r| r.target[0]).collect();
    let mut ys: Vec<f64> = res.iter().map(|r| r.target[1]).collect();
    let uniq = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    };
    uniq(&mut xs);
    uniq(&mut ys);
    let mut g = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for r in res {
        let i = xs
            .iter()
            .position(|x| (x - r.target[0]).abs() < 1e-9)
            .expect("x");
        let j = ys
            .iter()
            .position(|y| (y - r.target[1]).abs() < 1e-9)
            .expect("y");
        g[j][i] = f(r);
    }
    (xs, ys, g)
}

/// Bilinear interpolation of the grid at (x, y); NaN where a corner is missing.
fn bilinear(xs: &[f64], ys: &[f64], g: &[Vec<f64>], x: f64, y: f64) -> f64 {
    let cell = |v: &[f64], p: f64| -> (usize, f64) {
        if v.len() == 1 {
            return (0, 0.0);
        }
        let k = v.partition_point(|a| *a <= p).clamp(1, v.len() - 1) - 1;
        (k, ((p - v[k]) / (v[k + 1] - v[k])).clamp(0.0, 1.0))
    };
    let (i, fx) = cell(xs, x);
    let (j, fy) = cell(ys, y);
    let i1 = (i + 1).min(xs.len() - 1);
    let j1 = (j + 1).min(ys.len() - 1);
    let a = g[j][i] * (1.0 - fx) + g[j][i1] * fx;
    let b = g[j1][i] * (1.0 - fx) + g[j1][i1] * fx;
    a * (1.0 - fy) + b * fy
}

/// Figs. 6-7: rows without / with payload, columns IK / DCLM, one colour bar per row.
pub(super) fn heatmaps(r0: &[GridPoseResult], r1: &[GridPoseResult], position: bool) -> String {
    let (unit, scale, what) = if position {
        ("mm", 1e3, "position error")
    } else {
        ("deg", 180.0 / std::f64::consts::PI, "orientation error")
    };
    let panel = 260.0;
    let (mx, my) = (70.0, 50.0);
    let gap = 60.0;
    let bar_w = 18.0;
    let width = mx + 2.0 * panel + gap + 110.0;
    let height = my + 2.0 * (panel + 70.0);
    let mut svg = Svg::new();
    svg.root(width, height, false)
        .attr("font-family", "sans-serif")
        .attr("font-size", "12")
        .open();
    svg.el("rect")
        .attr("width", "100%")
        .attr("height", "100%")
        .attr("fill", "white")
        .end();
    svg.el("text")
        .num("x", width / 2.0, S)
        .attr("y", "22")
        .attr("font-size", "15")
        .attr("text-anchor", "middle")
        .text(&format!(
            "IPAnema 3 {what} [{unit}], x-y plane (z = 0 m): IK (left) vs DCLM (right), simulated"
        ));
    for (row, (res, label)) in [(r0, "without payload"), (r1, "73 kg payload")]
        .iter()
        .enumerate()
    {
        if res.is_empty() {
            continue;
        }
        let f_ik = |r: &GridPoseResult| if position { r.ik.0 } else { r.ik.1 } * scale;
        let f_dc = |r: &GridPoseResult| if position { r.dclm.0 } else { r.dclm.1 } * scale;
        let vmax = res
            .iter()
            .flat_map(|r| [f_ik(r), f_dc(r)])
            .fold(0.0, f64::max)
            .max(1e-12);
        let y0 = my + row as f64 * (panel + 70.0);
        for (col, (f, name)) in [
            (&f_ik as &dyn Fn(&GridPoseResult) -> f64, "IK"),
            (&f_dc, "DCLM"),
        ]
        .iter()
        .enumerate()
        {
            let x0 = mx + col as f64 * (panel + gap);
            let (xs, ys, g) = grid_values(res, *f);
            let (xa, xb) = (xs[0], xs[xs.len() - 1]);
            let (ya, yb) = (ys[0], ys[ys.len() - 1]);
            let sx = |x: f64| {
                if xb > xa {
                    x0 + (x - xa) / (xb - xa) * panel
                } else {
                    x0 + panel / 2.0
                }
            };
            let sy = |y: f64| {
                if yb > ya {
                    y0 + panel - (y - ya) / (yb - ya) * panel
                } else {
                    y0 + panel / 2.0
                }
            };
            let cells = 30;
            let c = panel / cells as f64;
            for j in 0..cells {
                for i in 0..cells {
                    let x = xa + (i as f64 + 0.5) / cells as f64 * (xb - xa);
                    let y = yb - (j as f64 + 0.5) / cells as f64 * (yb - ya);
                    let v = bilinear(&xs, &ys, &g, x, y);
                    if v.is_finite() {
                        let (px, py) = (x0 + i as f64 * c, y0 + j as f64 * c);
                        svg.rect(px, py, c + 0.3, c + 0.3, Prec::Fixed(1))
                            .attr("fill", &colour(v / vmax))
                            .end();
                    }
                }
            }
            for r in res.iter() {
                let at = [sx(r.target[0]), sy(r.target[1])];
                svg.circle(at, 3.0, Prec::Fixed(2))
                    .attr("fill", "black")
                    .title(&format!(
                        "({}, {}) m: {:.3} {unit}",
                        r.target[0],
                        r.target[1],
                        f(r)
                    ));
            }
            svg.rect(x0, y0, panel, panel, S)
                .attr("fill", "none")
                .attr("stroke", "black")
                .end();
            svg.text_at(x0 + panel / 2.0, y0 - 6.0, "middle", S)
                .text(&format!("{name}, {label}"));
            for x in &xs {
                svg.text_at(sx(*x), y0 + panel + 14.0, "middle", Prec::Fixed(1))
                    .attr("font-size", "10")
                    .text(&format!("{x}"));
            }
            for y in &ys {
                svg.text_at(x0 - 4.0, sy(*y) + 4.0, "end", Prec::Fixed(1))
                    .attr("font-size", "10")
                    .text(&format!("{y}"));
            }
            svg.text_at(x0 + panel / 2.0, y0 + panel + 30.0, "middle", S)
                .text("x [m]");
            let at = [x0 - 30.0, y0 + panel / 2.0];
            svg.text_at(at[0], at[1], "middle", S)
                .rotate(-90.0, at, S)
                .text("y [m]");
        }
        // Colour bar of the row.
        let bx = mx + 2.0 * panel + gap + 20.0;
        let steps = 64;
        for k in 0..steps {
            let v = 1.0 - (k as f64 + 0.5) / steps as f64;
            svg.el("rect")
                .num("x", bx, S)
                .num("y", y0 + k as f64 * panel / steps as f64, Prec::Fixed(2))
                .num("width", bar_w, S)
                .num("height", panel / steps as f64 + 0.3, Prec::Fixed(2))
                .attr("fill", &colour(v))
                .end();
        }
        svg.rect(bx, y0, bar_w, panel, S)
            .attr("fill", "none")
            .attr("stroke", "black")
            .end();
        for k in 0..=4 {
            let v = vmax * k as f64 / 4.0;
            let y = y0 + panel - panel * k as f64 / 4.0;
            svg.el("text")
                .num("x", bx + bar_w + 4.0, S)
                .num("y", y + 4.0, Prec::Fixed(1))
                .attr("font-size", "10")
                .text(&format!("{v:.3}"));
        }
        svg.el("text")
            .num("x", bx, S)
            .num("y", y0 - 6.0, S)
            .attr("font-size", "11")
            .text(&format!("[{unit}]"));
    }
    svg.finish()
}
