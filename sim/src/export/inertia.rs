//! The mass, centre of mass and inertia of a rigid part, from its boxes (uniform density each), as rapier
//! and MuJoCo compute them for colliders and geoms with a given mass.

use crate::{Layout, PlacedBox};

/// Mass properties of one rigid part, in the part's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass relative to the part's origin (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, along the part's axes (kg m^2), row by row.
    pub inertia: [[f64; 3]; 3],
}

/// The mass properties of part `p` of `layout`.
pub fn part_inertial(layout: &Layout, p: usize) -> Inertial {
    let boxes: Vec<&PlacedBox> = layout.boxes.iter().filter(|b| b.part == p).collect();
    let mass: f64 = boxes.iter().map(|b| b.mass).sum();
    let mut com = [0.0; 3];
    if mass > 0.0 {
        for b in &boxes {
            for (c, o) in com.iter_mut().zip(b.offset) {
                *c += b.mass * o / mass;
            }
        }
    }
    let mut inertia = [[0.0; 3]; 3];
    for b in &boxes {
        let own = box_inertia(b);
        let d = [0, 1, 2].map(|k| b.offset[k] - com[k]);
        let d2: f64 = d.iter().map(|x| x * x).sum();
        for i in 0..3 {
            for j in 0..3 {
                let shift = if i == j { d2 } else { 0.0 } - d[i] * d[j];
                inertia[i][j] += own[i][j] + b.mass * shift;
            }
        }
    }
    Inertial { mass, com, inertia }
}

/// A box's inertia about its centre, along the part's axes: R diag(I) R^T, R's columns its axes.
fn box_inertia(b: &PlacedBox) -> [[f64; 3]; 3] {
    let [hx, hy, hz] = b.half;
    // A solid box of full sides 2h: m (b^2 + c^2) / 12 = m (hb^2 + hc^2) / 3.
    let own = [
        b.mass * (hy * hy + hz * hz) / 3.0,
        b.mass * (hx * hx + hz * hz) / 3.0,
        b.mass * (hx * hx + hy * hy) / 3.0,
    ];
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| b.axes[k][i] * own[k] * b.axes[k][j]).sum();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::Body;

    fn layout(json: &str) -> Layout {
        Layout::of(&Body::build(&robot::body::from_json(json).unwrap()).unwrap())
    }

    #[test]
    fn a_lone_core_is_one_box_about_its_centre() {
        let l = layout(r#"{"module":"core"}"#);
        let i = part_inertial(&l, 0);
        let b = l.boxes[0];
        assert_eq!(i.mass, b.mass);
        assert_eq!(i.com, [0.0; 3]);
        let [hx, hy, _] = b.half;
        assert!((i.inertia[2][2] - b.mass * (hx * hx + hy * hy) / 3.0).abs() < 1e-15);
        assert_eq!(i.inertia[0][1], 0.0);
    }

    #[test]
    fn a_brick_beside_the_core_shifts_the_centre_and_adds_its_parallel_axis_term() {
        let l =
            layout(r#"{"module":"core","children":{"front":{"module":"brick","rotation":90}}}"#);
        let i = part_inertial(&l, 0);
        let (core, brick) = (l.boxes[0], l.boxes[1]);
        let x = brick.mass * brick.offset[0] / (core.mass + brick.mass);
        assert!((i.com[0] - x).abs() < 1e-15);
        // About z: both boxes' own terms plus m d^2 of each about the common centre.
        let own = |b: PlacedBox| {
            let h: Vec<f64> = (0..3)
                .map(|axis| (0..3).map(|k| (b.axes[k][axis] * b.half[k]).abs()).sum())
                .collect();
            b.mass * (h[0] * h[0] + h[1] * h[1]) / 3.0
        };
        let expected =
            own(core) + own(brick) + core.mass * x * x + brick.mass * (brick.offset[0] - x).powi(2);
        assert!(
            (i.inertia[2][2] - expected).abs() < 1e-12,
            "{:?}",
            i.inertia
        );
    }
}
