//! Scanning along the edges (paper §3, Fig. 3): from one corner towards the next, the
//! position of the next module is predicted at distance `d` and angle `theta` from the current
//! one, a frame the size of a module is put around it, and the centre of the object found in
//! the frame becomes the current point. The extracted equations read
//!
//! ```text
//! theta = atan((y_B - y_A) / (x_B - x_A))            (1)
//! x = x_A + d cos(theta)                             (2)
//! y = y_A + d sin(theta)                             (3)
//! ```
//!
//! with `A` the current point; we evaluate (1) with `atan2` so every quadrant works. The
//! angle is aimed at the end corner `B` for the first step, then taken from the latest two
//! points (the text says "using the current point and the point B"; aiming at `B` cuts
//! across a strongly curved edge, while the latest two points follow it, which is the
//! "updated from the latest points" of the issue). The distance: the text updates it from
//! the corner `A` and the current point (`|current - A_0| / k`), a chord that falls short
//! of the arc on a curved edge; we take it from the latest two points whose position along
//! the edge was measured (at most two steps apart), kept within half to twice the first `d`.
//! The first `d` is the thickness of the finder bars measured from the region's border.
//!
//! The object in a frame (a departure in detail, not in kind, from the text's "centre of the
//! object"): where the prediction is dark in the thresholded (not closed) image, the centre
//! across the edge is the middle of the dark run through it when the module inside is light,
//! else half a module inside the run's outer end (the quiet zone bounds every edge module);
//! along the edge, the middle of the dark run when it ends within the frame. Inside a solid
//! finder bar the position along the edge is not observable: the point is marked so the DLT
//! uses it as a line, not a point, and the bar is resampled to the module count. A scan ends
//! when the prediction leaves the closed region.
//!
//! The two edges whose modules are (nearly) all dark are the finder L, their common corner is
//! the symbol's bottom-left corner; the other two are clock tracks, and their dark modules
//! (every other module) give the module count (`2 x` the dark ones).

use glam::DVec2;

use super::encode::data_regions;
use super::localise::Mask;
use super::DmcError;

/// One module found along an edge.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct EdgeModule {
    /// Image position of its centre.
    pub pos: [f64; 2],
    /// Whether a dark object was found in its frame.
    pub dark: bool,
    /// Whether its position along the edge was measured (false inside a solid bar, and for
    /// light modules, whose position is the prediction).
    pub along_measured: bool,
    /// Unit direction of the edge there (image).
    pub dir: [f64; 2],
}

impl EdgeModule {
    /// The position.
    #[must_use]
    pub fn p(&self) -> DVec2 {
        DVec2::from_array(self.pos)
    }
}

/// The four scanned edges in the symbol's frame.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Scanned {
    /// Module rows (from the right clock track).
    pub rows: usize,
    /// Module columns (from the top clock track).
    pub cols: usize,
    /// Module pitch estimate in pixels.
    pub pitch: f64,
    /// Left finder edge, modules `(0, 0)` to `(rows-1, 0)`.
    pub left: Vec<EdgeModule>,
    /// Bottom finder edge, modules `(rows-1, 0)` to `(rows-1, cols-1)`.
    pub bottom: Vec<EdgeModule>,
    /// Right clock track, modules `(rows-1, cols-1)` up to `(0, cols-1)`.
    pub right: Vec<EdgeModule>,
    /// Top clock track, modules `(0, 0)` to `(0, cols-1)`.
    pub top: Vec<EdgeModule>,
}

impl Scanned {
    /// The four corner module centres: top-left `(0, 0)`, top-right `(0, cols-1)`, bottom-right
    /// `(rows-1, cols-1)`, bottom-left `(rows-1, 0)`.
    #[must_use]
    pub fn corners(&self) -> [DVec2; 4] {
        [
            self.top[0].p(),
            self.top[self.cols - 1].p(),
            self.bottom[self.cols - 1].p(),
            self.left[self.rows - 1].p(),
        ]
    }

    /// Every edge module with its `(row, column)`.
    #[must_use]
    pub fn modules(&self) -> Vec<((usize, usize), EdgeModule)> {
        let (r, c) = (self.rows, self.cols);
        let mut out = Vec::new();
        out.extend(self.left.iter().enumerate().map(|(k, m)| ((k, 0), *m)));
        out.extend(
            self.bottom
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, m)| ((r - 1, k), *m)),
        );
        out.extend(
            self.right
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, m)| ((r - 1 - k, c - 1), *m)),
        );
        out.extend(
            self.top
                .iter()
                .enumerate()
                .skip(1)
                .take(c.saturating_sub(2))
                .map(|(k, m)| ((0, k), *m)),
        );
        out
    }
}

/// What a frame saw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameResult {
    /// The frame's final centre (the prediction when no object was found).
    pub centre: DVec2,
    /// Whether a dark module is there: at least half of the frame's central half is set.
    pub found: bool,
    /// Whether the object ran through both ends of the frame along `u`.
    pub spans_along: bool,
}

/// Share of set samples in the `size x size` square at `p` with axes `u`, `v`.
#[must_use]
pub fn central_fill(mask: &Mask, p: DVec2, u: DVec2, v: DVec2, size: f64) -> f64 {
    let n = (size.ceil() as usize).clamp(3, 24);
    let mut set = 0;
    for i in 0..n {
        for j in 0..n {
            let a = ((i as f64 + 0.5) / n as f64 - 0.5) * size;
            let b = ((j as f64 + 0.5) / n as f64 - 0.5) * size;
            set += usize::from(mask.at_point(p + u * a + v * b));
        }
    }
    set as f64 / (n * n) as f64
}

/// Whether a dark module is at `p`, and if so the iterative centroid of the set pixels in a
/// `d x d` frame centred at `p` with axes `u` (unit, along the edge) and its perpendicular
/// (module docs); a centroid more than 0.6 module from `p` is not trusted.
#[must_use]
pub fn measure_frame(mask: &Mask, p: DVec2, u: DVec2, d: f64, iterations: usize) -> FrameResult {
    let v = u.perp();
    let none = FrameResult {
        centre: p,
        found: false,
        spans_along: false,
    };
    if central_fill(mask, p, u, v, 0.5 * d) < 0.5 {
        return none;
    }
    let n = (d.ceil() as usize).clamp(5, 48);
    let mut centre = p;
    let mut spans_along = false;
    for _ in 0..iterations {
        let (mut sum_a, mut sum_b, mut count) = (0.0, 0.0, 0usize);
        for i in 0..n {
            let a = ((i as f64 + 0.5) / n as f64 - 0.5) * d;
            for j in 0..n {
                let b = ((j as f64 + 0.5) / n as f64 - 0.5) * d;
                if mask.at_point(centre + u * a + v * b) {
                    sum_a += a;
                    sum_b += b;
                    count += 1;
                }
            }
        }
        if count == 0 {
            break;
        }
        // A solid bar: set at 0.8 d on both sides along u (beyond a module's half width even
        // when d underestimates the pitch by a third).
        let side = |sign: f64| {
            (0..5).any(|j| {
                let b = (f64::from(j) / 4.0 - 0.5) * 0.5 * d;
                mask.at_point(centre + u * (sign * 0.8 * d) + v * b)
            })
        };
        spans_along = side(1.0) && side(-1.0);
        let (ca, cb) = (sum_a / count as f64, sum_b / count as f64);
        centre += if spans_along { v * cb } else { u * ca + v * cb };
    }
    if (centre - p).length() > 0.6 * d {
        // Dark, but the centroid ran off: the position is the prediction, unmeasured.
        return FrameResult {
            centre: p,
            found: true,
            spans_along: true,
        };
    }
    FrameResult {
        centre,
        found: true,
        spans_along,
    }
}

/// Distance from `p` along the unit direction `dir` to where `mask` stops being set
/// (0.25 px steps, at most `limit`); `None` when `p` is not set or the run does not end.
fn run_end(mask: &Mask, p: DVec2, dir: DVec2, limit: f64) -> Option<f64> {
    let mut t = 0.0;
    if !mask.at_point(p) {
        return None;
    }
    while t < limit {
        if !mask.at_point(p + dir * (t + 0.25)) {
            return Some(t + 0.125);
        }
        t += 0.25;
    }
    None
}

/// The module centre near the prediction `pred` on an edge with unit direction `u` and
/// outward normal `n`: across the edge, from the dark run of `mask` (below); along the edge, the middle of the dark run of `mask` through it when that
/// run ends inside the frame (a module bounded by light ones), else the prediction (inside a
/// solid bar, or a light module).
fn snap(mask: &Mask, pred: DVec2, u: DVec2, n: DVec2, d: f64) -> EdgeModule {
    let mut p = pred;
    let dark = central_fill(mask, pred, u, n, 0.5 * d) >= 0.5;
    // Perpendicular, for a dark module: the middle of its dark run across the edge when the
    // module inside it is light, else half a module inside the run's outer end (the quiet
    // zone bounds every edge module on the outside).
    if dark {
        if let Some(q) = (0..=4)
            .map(|k| pred - n * (f64::from(k) * 0.125 * d))
            .find(|q| mask.at_point(*q))
        {
            if let Some(out) = run_end(mask, q, n, 1.5 * d) {
                let inward = run_end(mask, q, -n, 1.5 * d);
                p = match inward {
                    Some(i) if out + i < 1.6 * d => q + n * ((out - i) / 2.0),
                    _ => q + n * (out - 0.5 * d),
                };
            }
        }
    }
    let mut along_measured = false;
    if dark {
        // Forward first, so a prediction short of the module does not fall back on the last.
        let start = [0, 1, 2, -1, -2]
            .into_iter()
            .map(|k| p + u * (f64::from(k) * 0.125 * d))
            .find(|q| mask.at_point(*q));
        if let Some(q) = start {
            let fwd = run_end(mask, q, u, 1.5 * d);
            let back = run_end(mask, q, -u, 1.5 * d);
            if let (Some(f), Some(b)) = (fwd, back) {
                if f + b < 1.6 * d {
                    p = q + u * ((f - b) / 2.0);
                    along_measured = true;
                }
            }
        }
    }
    EdgeModule {
        pos: p.to_array(),
        dark,
        along_measured,
        dir: u.to_array(),
    }
}

/// Scans from the module centre `a` towards `b` (module docs) while the predicted centre is
/// inside the closed region, returning one module per step; `d` is the first step length and
/// `centre` a point inside the symbol (to orient the outward normal).
#[must_use]
pub fn scan_edge(
    mask: &Mask,
    closed: &Mask,
    a: DVec2,
    b: DVec2,
    d: f64,
    centre: DVec2,
) -> Vec<EdgeModule> {
    let start_dir = (b - a).normalize_or(DVec2::X);
    let outward = |u: DVec2| {
        let n = u.perp();
        if n.dot(a - centre) < 0.0 {
            -n
        } else {
            n
        }
    };
    let first = snap(mask, a, start_dir, outward(start_dir), d);
    let mut out = vec![first];
    let mut d = d;
    let d_first = d;
    // The last point whose position along the edge was measured, with its index.
    let mut anchor = first.along_measured.then_some((0usize, first.p()));
    for k in 1..512 {
        // Eq. 1 from the latest two points (towards B for the first step), eqs. 2-3.
        let cur = out[k - 1].p();
        let heading = if k == 1 {
            b - cur
        } else {
            cur - out[k - 2].p()
        };
        let theta = heading.y.atan2(heading.x);
        let u = DVec2::new(theta.cos(), theta.sin());
        let pred = cur + u * d;
        // Past the end: neither the predicted centre nor the next module's near half is in
        // the closed region (a light clock module's notch may be left open by the closing).
        if !closed.at_point(pred) && !closed.at_point(pred + u * (0.75 * d)) {
            break;
        }
        let mut m = snap(mask, pred, u, outward(u), d);
        if m.along_measured && (m.p() - cur).dot(u) < 0.5 * d {
            // The run found is the current module's: the step is not measured.
            m.pos = pred.to_array();
            m.along_measured = false;
        }
        out.push(m);
        if m.along_measured {
            // The distance from the latest measured points, within half to twice the first.
            if let Some((j, q)) = anchor {
                let step = (m.p() - q).length() / (k - j) as f64;
                if (k - j) <= 2 {
                    d = step.clamp(0.5 * d_first, 2.0 * d_first);
                }
            }
            anchor = Some((k, m.p()));
        }
    }
    out
}

/// Finder-bar thickness from the region border: walking inward across each side of the
/// region's quadrilateral at 24 places, the length of the dark run of `mask` that starts at
/// the border of `closed`; the lower quartile of the runs (bars and clock modules with a light
/// neighbour inside are one module thick, the others thicker).
#[must_use]
pub fn border_pitch(mask: &Mask, closed: &Mask, corners: &[DVec2; 4]) -> Option<f64> {
    let centre = corners.iter().copied().sum::<DVec2>() / 4.0;
    let mut runs = Vec::new();
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        let len = (b - a).length();
        let along = (b - a) / len.max(1e-9);
        let mut inward = along.perp();
        if inward.dot(centre - a) < 0.0 {
            inward = -inward;
        }
        for j in 0..24 {
            let f = 0.15 + 0.7 * f64::from(j) / 23.0;
            let mut p = a + (b - a) * f - inward * (0.15 * len);
            let step = 0.5;
            let mut travelled = 0.0;
            while !closed.at_point(p) && travelled < 0.5 * len {
                p += inward * step;
                travelled += step;
            }
            if travelled >= 0.5 * len {
                continue;
            }
            let mut run = 0.0;
            let mut gap = 0.0;
            while run < 0.5 * len {
                if mask.at_point(p) {
                    run += step + gap;
                    gap = 0.0;
                } else {
                    gap += step;
                    if gap > 1.0 {
                        break;
                    }
                }
                p += inward * step;
            }
            if run >= 2.0 {
                runs.push(run);
            }
        }
    }
    if runs.len() < 8 {
        return None;
    }
    runs.sort_by(f64::total_cmp);
    Some(runs[runs.len() / 4])
}

/// The corner module centre half a module inside the region corner `c` whose neighbours are
/// `prev` and `next`.
fn corner_module(c: DVec2, prev: DVec2, next: DVec2, d: f64) -> DVec2 {
    let e1 = (prev - c).normalize_or_zero();
    let e2 = (next - c).normalize_or_zero();
    c + (e1 + e2) * (d / 2.0)
}

/// Resamples a scanned polyline to `n` points equally spaced along it (for a solid bar whose
/// steps are not observable), keeping the end points.
fn resample(points: &[EdgeModule], n: usize) -> Vec<EdgeModule> {
    let mut cum = vec![0.0];
    for w in points.windows(2) {
        cum.push(cum.last().copied().unwrap_or(0.0) + (w[1].p() - w[0].p()).length());
    }
    let total = cum.last().copied().unwrap_or(0.0);
    (0..n)
        .map(|k| {
            let target = total * k as f64 / (n - 1).max(1) as f64;
            let i = cum
                .partition_point(|&c| c < target)
                .clamp(1, points.len() - 1);
            let (c0, c1) = (cum[i - 1], cum[i]);
            let f = if c1 > c0 {
                (target - c0) / (c1 - c0)
            } else {
                0.0
            };
            let p = points[i - 1].p().lerp(points[i].p(), f);
            let exact = points.iter().find(|m| (m.p() - p).length() < 1e-9);
            exact.copied().unwrap_or(EdgeModule {
                pos: p.to_array(),
                dark: true,
                along_measured: false,
                dir: points[i].dir,
            })
        })
        .collect()
}

fn dark_share(e: &[EdgeModule]) -> f64 {
    e.iter().filter(|m| m.dark).count() as f64 / e.len().max(1) as f64
}

/// Scans the four edges of the region with corners `corners` (clockwise in the image),
/// identifies the finder and the clock tracks, and reads the module count.
///
/// # Errors
/// [`DmcError::Scan`] when the finder L is not found, the module count is not a Data Matrix
/// size, or the edges disagree.
pub fn scan(mask: &Mask, closed: &Mask, corners: &[DVec2; 4]) -> Result<Scanned, DmcError> {
    let d0 = border_pitch(mask, closed, corners)
        .ok_or_else(|| DmcError::Scan("no finder bar found along the region's border".into()))?;
    let centre = corners.iter().copied().sum::<DVec2>() / 4.0;
    // Corner module centres: half a module inside the region's corners along both sides.
    let centres: [DVec2; 4] = std::array::from_fn(|i| {
        corner_module(corners[i], corners[(i + 3) % 4], corners[(i + 1) % 4], d0)
    });
    // First pass: each side from corner i to i + 1.
    let shares: [f64; 4] = std::array::from_fn(|i| {
        dark_share(&scan_edge(
            mask,
            closed,
            centres[i],
            centres[(i + 1) % 4],
            d0,
            centre,
        ))
    });
    // The finder L: the adjacent pair of sides with the largest dark share; side i joins
    // corners i and i + 1, so sides i - 1 and i meet at corner i.
    let l = (0..4)
        .max_by(|&i, &j| {
            (shares[(i + 3) % 4] + shares[i]).total_cmp(&(shares[(j + 3) % 4] + shares[j]))
        })
        .unwrap_or(0);
    let finder_min = shares[(l + 3) % 4].min(shares[l]);
    let clock_max = shares[(l + 1) % 4].max(shares[(l + 2) % 4]);
    if finder_min < 0.7 || clock_max > 0.8 || finder_min < clock_max + 0.15 {
        return Err(DmcError::Scan(format!(
            "no finder L and clock tracks: dark shares of the sides {shares:.2?}"
        )));
    }
    // Clockwise in the image: bottom-left (the L corner), top-left, top-right, bottom-right.
    let bl = centres[l];
    let tl = centres[(l + 1) % 4];
    let tr = centres[(l + 2) % 4];
    let br = centres[(l + 3) % 4];
    // Second pass with the roles known: each finder bar from the L corner to its end, whose
    // centre is half a module inside the closed region's border; then the clock tracks from
    // those dark ends towards the light corner, d from the previous edge.
    let bar = |to: DVec2| {
        let mut e = scan_edge(mask, closed, bl, to, d0, centre);
        if let [.., a, b] = e.as_slice() {
            let u = (b.p() - a.p()).normalize_or(DVec2::X);
            let end = run_end(closed, b.p(), u, 2.0 * d0)
                .map_or(b.p(), |t| b.p() + u * (t - 0.5 * (b.p() - a.p()).length()));
            let last = e.len() - 1;
            if (end - e[last].p()).length() > 0.5 * d0 {
                e.push(EdgeModule {
                    pos: end.to_array(),
                    ..e[last]
                });
            } else {
                e[last].pos = end.to_array();
            }
        }
        e
    };
    let left_up = bar(tl);
    let bottom = bar(br);
    let (Some(top_start), Some(right_start)) = (left_up.last(), bottom.last()) else {
        return Err(DmcError::Scan("a finder bar has no modules".into()));
    };
    let top = scan_edge(mask, closed, top_start.p(), tr, d0, centre);
    let right = scan_edge(mask, closed, right_start.p(), tr, d0, centre);
    if top.len() < 2 || right.len() < 2 {
        return Err(DmcError::Scan(
            "a clock track has fewer than two modules".into(),
        ));
    }
    // A clock track ends on the light corner, which the closing leaves open: an odd count
    // lacks it.
    let cols = top.len().next_multiple_of(2);
    let rows = right.len().next_multiple_of(2);
    if data_regions(rows, cols).is_none() {
        return Err(DmcError::Scan(format!(
            "the clock tracks give {rows}x{cols} modules, not a Data Matrix size (steps: {} and {})",
            right.len(),
            top.len()
        )));
    }
    // A finder edge's steps along the solid bar are not observable: it is resampled to the
    // clock track's count, when the counts roughly agree.
    let finder = |e: Vec<EdgeModule>, n: usize, name: &str| -> Result<Vec<EdgeModule>, DmcError> {
        if e.len() >= 2 && e.len() * 4 >= n * 3 && e.len() * 3 <= n * 4 {
            Ok(resample(&e, n))
        } else {
            Err(DmcError::Scan(format!(
                "the {name} finder edge has {} modules where the clock track gives {n}",
                e.len()
            )))
        }
    };
    let clock = |mut e: Vec<EdgeModule>, n: usize| -> Vec<EdgeModule> {
        e.truncate(n);
        while e.len() < n {
            let (a, b) = (e[e.len() - 2], e[e.len() - 1]);
            e.push(EdgeModule {
                pos: (b.p() * 2.0 - a.p()).to_array(),
                dark: false,
                along_measured: false,
                dir: b.dir,
            });
        }
        e
    };
    let mut left: Vec<EdgeModule> = finder(left_up, rows, "left")?;
    left.reverse();
    let bottom = finder(bottom, cols, "bottom")?;
    let mut top = clock(top, cols);
    let mut right = clock(right, rows);
    // The light top-right corner is predicted by both clock tracks: take the mean.
    let corner = (top[cols - 1].p() + right[rows - 1].p()) / 2.0;
    top[cols - 1].pos = corner.to_array();
    right[rows - 1].pos = corner.to_array();
    // Light clock modules: between their measured neighbours.
    for e in [&mut top, &mut right] {
        for k in 1..e.len() - 1 {
            if !e[k].dark && e[k - 1].dark && e[k + 1].dark {
                e[k].pos = ((e[k - 1].p() + e[k + 1].p()) / 2.0).to_array();
            }
        }
    }
    let pitch = (top.windows(2).chain(right.windows(2)))
        .map(|w| (w[1].p() - w[0].p()).length())
        .sum::<f64>()
        / (cols + rows - 2) as f64;
    Ok(Scanned {
        rows,
        cols,
        pitch,
        left,
        bottom,
        right,
        top,
    })
}
