//! Morphological traits of a body, exactly as docs/conventions.md defines them.

use crate::body::{Body, ModuleKind};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// The traits computed from the body alone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Morphology {
    /// Number of modules, the core included.
    pub size: u32,
    /// Number of joints.
    pub joints: u32,
    /// Number of bricks.
    pub bricks: u32,
    /// Bounding-box extent in cells along x, y, z.
    pub extent: [u32; 3],
    /// min(extent_x, extent_y) / max(extent_x, extent_y).
    pub proportion: f64,
    /// size / (extent_x * extent_y * extent_z).
    pub coverage: f64,
    /// Leaves over the limit of possible limbs (see docs/conventions.md).
    pub limbs: f64,
    /// Best mirror symmetry about the core's x-z or y-z plane: share of off-plane modules whose mirror cell is filled.
    pub symmetry: f64,
    /// Modules with every slot filled over the most such modules a body of this size can have.
    pub branching: f64,
}

impl Morphology {
    /// Computes every morphological trait of a body.
    pub fn of(body: &Body) -> Morphology {
        let size = body.size();
        let joints = body.joint_count();
        let bricks = body
            .modules()
            .iter()
            .filter(|m| m.kind == ModuleKind::Brick)
            .count();
        let extent = body.extent();
        let (ex, ey, ez) = (extent[0] as f64, extent[1] as f64, extent[2] as f64);
        let leaves = body.modules().iter().filter(|m| m.is_leaf()).count();
        Morphology {
            size: size as u32,
            joints: joints as u32,
            bricks: bricks as u32,
            extent,
            proportion: ex.min(ey) / ex.max(ey),
            coverage: size as f64 / (ex * ey * ez),
            limbs: limbs(leaves, size),
            symmetry: symmetry(body),
            branching: branching(body),
        }
    }
}

/// The most leaves a body of `size` modules can have (docs/conventions.md).
pub fn limb_limit(size: usize) -> usize {
    if size < 6 {
        size.saturating_sub(1)
    } else {
        let s = size - 6;
        2 * (s / 3) + s % 3 + 4
    }
}

fn limbs(leaves: usize, size: usize) -> f64 {
    if leaves == 0 {
        return 0.0;
    }
    leaves as f64 / limb_limit(size) as f64
}

fn symmetry(body: &Body) -> f64 {
    let cells: HashSet<_> = body.modules().iter().map(|m| m.cell).collect();
    let mirrored = |flip: fn(crate::grid::Cell) -> crate::grid::Cell,
                    on_plane: fn(crate::grid::Cell) -> bool| {
        let off: Vec<_> = cells.iter().filter(|c| !on_plane(**c)).collect();
        if off.is_empty() {
            return 0.0;
        }
        let hits = off.iter().filter(|c| cells.contains(&flip(***c))).count();
        hits as f64 / off.len() as f64
    };
    let about_xz = mirrored(|c| crate::grid::Cell::new(c.x, -c.y, c.z), |c| c.y == 0);
    let about_yz = mirrored(|c| crate::grid::Cell::new(-c.x, c.y, c.z), |c| c.x == 0);
    about_xz.max(about_yz)
}

fn branching(body: &Body) -> f64 {
    let size = body.size();
    if size < 5 {
        return 0.0;
    }
    let full = body
        .modules()
        .iter()
        .filter(|m| m.kind != ModuleKind::Joint && m.children == m.kind.slots().len())
        .count();
    // A full brick spends three modules on its children, a full core four.
    let most = (size - 2) / 3;
    full as f64 / most as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::from_json;

    fn morph(json: &str) -> Morphology {
        Morphology::of(&Body::build(&from_json(json).unwrap()).unwrap())
    }

    #[test]
    fn a_lone_core() {
        let m = morph(r#"{"module":"core"}"#);
        assert_eq!((m.size, m.joints, m.extent), (1, 0, [1, 1, 1]));
        assert_eq!((m.proportion, m.coverage, m.limbs), (1.0, 1.0, 0.0));
        assert_eq!((m.symmetry, m.branching), (0.0, 0.0));
    }

    #[test]
    fn an_l_shape_by_hand() {
        // core (0,0,0); front brick (1,0,0); its left brick (1,1,0); a joint on the core's back (-1,0,0).
        let m = morph(
            r#"{"module":"core","children":{
                "front":{"module":"brick","rotation":0,"children":{"left":{"module":"brick","rotation":0}}},
                "back":{"module":"joint","rotation":0}}}"#,
        );
        assert_eq!(m.size, 4);
        assert_eq!(m.joints, 1);
        assert_eq!(m.extent, [3, 2, 1]);
        assert_eq!(m.proportion, 2.0 / 3.0);
        assert_eq!(m.coverage, 4.0 / 6.0);
        // leaves: the left brick and the joint; limit for size 4 is 3.
        assert_eq!(m.limbs, 2.0 / 3.0);
        // about y-z: off-plane cells (1,0,0), (1,1,0), (-1,0,0); mirrors filled: (1,0,0)<->(-1,0,0) => 2/3.
        assert_eq!(m.symmetry, 2.0 / 3.0);
    }

    #[test]
    fn a_vertical_body_counts_height() {
        // A brick rotated 90 on the core's front grows its left child upwards.
        let m = morph(
            r#"{"module":"core","children":{"front":{"module":"brick","rotation":90,
                "children":{"left":{"module":"brick","rotation":0}}}}}"#,
        );
        assert_eq!(m.extent, [2, 1, 2]);
        assert_eq!(m.coverage, 3.0 / 4.0);
        assert_eq!(m.proportion, 0.5);
    }

    #[test]
    fn limb_limit_follows_the_design_formula() {
        let expected = [
            (1, 0),
            (2, 1),
            (5, 4),
            (6, 4),
            (7, 5),
            (8, 6),
            (9, 6),
            (10, 7),
            (12, 8),
            (50, 34),
        ];
        for (size, limit) in expected {
            assert_eq!(limb_limit(size), limit, "size {size}");
        }
    }

    #[test]
    fn a_full_plus_branches() {
        let m = morph(
            r#"{"module":"core","children":{"front":{"module":"brick"},"left":{"module":"brick"},
                "right":{"module":"brick"},"back":{"module":"brick"}}}"#,
        );
        // One full module (the core); at most (5-2)/3 = 1.
        assert_eq!(m.branching, 1.0);
        assert_eq!(m.symmetry, 1.0);
        assert_eq!(m.limbs, 1.0);
    }
}
