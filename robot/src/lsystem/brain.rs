//! The CPG brain of an L-system robot: one oscillator per joint, couplings between neighbouring joints,
//! every weight queried from the CPPN on a substrate of the joints' grid cells (HyperNEAT).

use crate::body::Body;
use crate::brain::{CpgConnection, CpgNetwork};
use crate::cppn::Cppn;
use crate::genotype::{DecodeSettings, NeighbourRule, WeightMapping};
use crate::grid::Cell;

/// Pairs (i, j), i < j, of joints (indices in body joint order) whose cells lie at 3-D Manhattan
/// distance at most `distance`, in lexicographic order.
pub fn neighbours(body: &Body, distance: u32) -> Vec<(usize, usize)> {
    neighbours_by(body, NeighbourRule::Manhattan, distance)
}

/// Pairs (i, j), i < j, of joints (indices in body joint order) that `rule` couples at `distance`, in
/// lexicographic order.
pub fn neighbours_by(body: &Body, rule: NeighbourRule, distance: u32) -> Vec<(usize, usize)> {
    let cells = joint_cells(body);
    let mut pairs = Vec::new();
    for (i, a) in cells.iter().enumerate() {
        for (j, b) in cells.iter().enumerate().skip(i + 1) {
            if rule.coupled(*a, *b, distance) {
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
    let settings = DecodeSettings {
        neighbour_distance: distance,
        weight_scale: scale,
        neighbour_rule: NeighbourRule::Manhattan,
        weight_mapping: WeightMapping::Scaled,
        ..DecodeSettings::default()
    };
    cpg_network_with(body, cppn, &settings)
}

/// The CPG network of `body` as [`cpg_network`] builds it, with the couplings of
/// `settings.neighbour_rule` and the weights of `settings.weight_mapping`.
pub fn cpg_network_with(body: &Body, cppn: &Cppn, settings: &DecodeSettings) -> CpgNetwork {
    let cells = joint_cells(body);
    let mut scratch = Vec::with_capacity(cppn.slots());
    let (mapping, scale) = (settings.weight_mapping, settings.weight_scale);
    let mut query = |a: Cell, wa: f64, b: Cell, wb: f64| {
        let f = |c: i32| f64::from(c);
        let input = [f(a.x), f(a.y), f(a.z), wa, f(b.x), f(b.y), f(b.z), wb];
        mapping.weight(cppn.query_with(input, &mut scratch), scale)
    };
    let oscillator_weights = cells.iter().map(|&c| query(c, 1.0, c, -1.0)).collect();
    let connections = neighbours_by(body, settings.neighbour_rule, settings.neighbour_distance)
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
