//! Selection of the control points (paper §4): "fifteen control points from different parts of
//! the code": the corners of the symbol, the modules adjacent to the corners, and the rest
//! "distributed evenly across the finder pattern".
//!
//! The extracted text says "five fixed points ... which represent the corners", but a Data
//! Matrix has four corners, and four corners, their eight neighbours along the two edges that
//! meet there and three more points make the fifteen the paper counts; we read it that way. The
//! three are placed at a quarter, a half and three quarters of the finder L (from the top-left
//! corner down to the L corner and on to the bottom-right corner), each moved to the nearest
//! module of the L that is not already chosen.
//!
//! A control point inside a solid finder bar of printed modules has no measured position
//! along the bar (see [`super::scan`]); it carries the bar's direction and enters the DLT as
//! the line through it along the bar (one equation instead of two).

use glam::DVec2;

use super::scan::{EdgeModule, Scanned};

/// One control point: a module and where it was found in the image.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ControlPoint {
    /// Module row.
    pub row: usize,
    /// Module column.
    pub col: usize,
    /// Image position.
    pub image: [f64; 2],
    /// `Some(direction)` when only the position across `direction` is known (a line).
    pub line: Option<[f64; 2]>,
}

impl ControlPoint {
    /// The image position.
    #[must_use]
    pub fn p(&self) -> DVec2 {
        DVec2::from_array(self.image)
    }
}

/// Number of control points the paper uses.
pub const CONTROL_POINTS: usize = 15;

/// The fifteen control points of a scanned symbol (module docs).
#[must_use]
pub fn control_points(s: &Scanned) -> Vec<ControlPoint> {
    let (r, c) = (s.rows, s.cols);
    let mut chosen: Vec<(usize, usize)> = vec![
        (0, 0),
        (0, c - 1),
        (r - 1, c - 1),
        (r - 1, 0),
        (0, 1),
        (1, 0),
        (0, c - 2),
        (1, c - 1),
        (r - 1, c - 2),
        (r - 2, c - 1),
        (r - 2, 0),
        (r - 1, 1),
    ];
    // The finder L as a path of modules: (0,0) .. (r-1,0) .. (r-1,c-1).
    let path: Vec<(usize, usize)> = (0..r)
        .map(|k| (k, 0))
        .chain((1..c).map(|k| (r - 1, k)))
        .collect();
    for q in [1, 2, 3] {
        let target = (path.len() - 1) * q / 4;
        let pick = (0..path.len())
            .filter(|&i| !chosen.contains(&path[i]))
            .min_by_key(|&i| i.abs_diff(target));
        if let Some(i) = pick {
            chosen.push(path[i]);
        }
    }
    let modules = s.modules();
    chosen
        .into_iter()
        .filter_map(|rc| {
            let i = modules.iter().position(|(m, _)| *m == rc)?;
            let m = modules[i].1;
            Some(ControlPoint {
                row: rc.0,
                col: rc.1,
                image: m.pos,
                line: (m.dark && !m.along_measured).then(|| bar_direction(&modules, rc, &m)),
            })
        })
        .collect()
}

/// The local direction of the edge through module `rc`, from its neighbours on the edge.
fn bar_direction(
    modules: &[((usize, usize), EdgeModule)],
    rc: (usize, usize),
    m: &EdgeModule,
) -> [f64; 2] {
    let near: Vec<DVec2> = modules
        .iter()
        .filter(|((r, c), _)| {
            (r.abs_diff(rc.0) == 1 && *c == rc.1) || (c.abs_diff(rc.1) == 1 && *r == rc.0)
        })
        .map(|(_, e)| e.p())
        .collect();
    let dir = match near.as_slice() {
        [a, b] => (*b - *a).normalize_or(DVec2::from_array(m.dir)),
        _ => DVec2::from_array(m.dir),
    };
    dir.to_array()
}
