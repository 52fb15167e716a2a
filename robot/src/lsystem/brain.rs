//! The CPG brain of an L-system robot: one oscillator per joint, couplings between neighbouring joints,
//! every weight queried from the CPPN on a substrate of the joints' grid cells (HyperNEAT).

use crate::body::Body;
use crate::brain::{CpgConnection, CpgNetwork};
use crate::cppn::Cppn;
use crate::grid::Cell;

/// Pairs (i, j), i < j, of joints (indices in body joint order) whose cells lie at 3-D Manhattan
/// distance at most `distance`, in lexicographic order.
pub fn neighbours(body: &Body, distance: u32) -> Vec<(usize, usize)> {
    let cells = joint_cells(body);
    let mut pairs = Vec::new();
    for (i, a) in cells.iter().enumerate() {
        for (j, b) in cells.iter().enumerate().skip(i + 1) {
            if a.manhattan(*b).unsigned_abs() <= distance {
                pairs.push((i, j));
            }
        }
    }
    pairs
}

/// The joints' cells, in body joint order.
pub fn joint_cells(body: &Body) -> Vec<Cell> {
    body.joint_indices()
        .map(|i| body.modules()[i].cell)
        .collect()
}

/// The CPG network of `body`: oscillator i has w_i = scale * CPPN(x_i, y_i, z_i, +1, x_i, y_i, z_i, -1);
/// each neighbour pair (i, j), i < j, is a connection from i to j with
/// w = scale * CPPN(x_i, y_i, z_i, +1, x_j, y_j, z_j, +1). Coordinates are the joints' grid cells;
/// `scale` (rad/s) maps the CPPN's tanh output to a weight.
pub fn cpg_network(body: &Body, cppn: &Cppn, distance: u32, scale: f64) -> CpgNetwork {
    let cells = joint_cells(body);
    let mut scratch = Vec::with_capacity(cppn.slots());
    let mut query = |a: Cell, wa: f64, b: Cell, wb: f64| {
        let f = |c: i32| f64::from(c);
        let input = [f(a.x), f(a.y), f(a.z), wa, f(b.x), f(b.y), f(b.z), wb];
        scale * cppn.query_with(input, &mut scratch)
    };
    let oscillator_weights = cells.iter().map(|&c| query(c, 1.0, c, -1.0)).collect();
    let connections = neighbours(body, distance)
        .into_iter()
        .map(|(i, j)| CpgConnection {
            from: i,
            to: j,
            weight: query(cells[i], 1.0, cells[j], 1.0),
        })
        .collect();
    CpgNetwork {
        oscillator_weights,
        connections,
    }
}
