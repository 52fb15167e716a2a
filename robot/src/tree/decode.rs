//! Decoding a tree genome into a phenotype, and building a genome from a plain body.

use super::error::TreeError;
use super::genes::check;
use super::{Gene, TreeGenome};
use crate::body::{Body, BodyError, BodyTree, ModuleKind, Node, path_name};
use crate::brain::{Brain, Oscillator, Phenotype};

/// The body of `genome` with at most `max_modules` modules, and one open-loop oscillator per joint in
/// body order. Genes must sit on joints only, and each must be finite and in range; a joint on a joint
/// is an error unless `allow_joint_on_joint`.
pub fn decode(
    genome: &TreeGenome,
    max_modules: usize,
    allow_joint_on_joint: bool,
) -> Result<Phenotype, TreeError> {
    let body = Body::build_with_limit(&genome.root, max_modules)?;
    if !allow_joint_on_joint {
        check_no_joint_on_joint(&genome.root)?;
    }
    let oscillators = joint_genes(&genome.root, &body)?;
    Ok(Phenotype {
        body,
        brain: Brain::Oscillators(oscillators),
    })
}

/// A [`BodyError::JointOnJoint`] naming the first joint that hangs on a joint.
pub fn check_no_joint_on_joint<P>(root: &Node<P>) -> Result<(), BodyError> {
    match root.joint_on_joint() {
        Some(path) => Err(BodyError::JointOnJoint {
            path: path_name(&path),
        }),
        None => Ok(()),
    }
}

/// The genes of every joint, in body order; `body` is `root` placed, whose module order is the same
/// depth-first pre-order this walk follows, so that errors can name paths without building them.
fn joint_genes(root: &Node<Gene>, body: &Body) -> Result<Vec<Oscillator>, TreeError> {
    let path = |k: usize| path_name(&body.modules()[k].path);
    let mut out = Vec::with_capacity(body.joint_count());
    let mut stack = vec![root];
    let mut k = 0;
    while let Some(node) = stack.pop() {
        match (node.kind, &node.payload) {
            (ModuleKind::Joint, Some(osc)) => {
                check(osc, || path(k))?;
                out.push(*osc);
            }
            (ModuleKind::Joint, None) => {
                return Err(TreeError::MissingOscillator { path: path(k) });
            }
            (kind, Some(_)) => {
                return Err(TreeError::UnexpectedOscillator {
                    kind,
                    path: path(k),
                });
            }
            (_, None) => {}
        }
        let kids: Vec<_> = node.children().map(|(_, c)| c).collect();
        stack.extend(kids.into_iter().rev());
        k += 1;
    }
    Ok(out)
}

/// `body` with the given genes on its joints, in body order (depth-first pre-order, canonical slots).
pub fn from_body(body: &BodyTree, oscillators: &[Oscillator]) -> Result<TreeGenome, TreeError> {
    let mut joints = 0;
    body.map(&mut |n| joints += usize::from(n.kind == ModuleKind::Joint));
    if joints != oscillators.len() {
        return Err(TreeError::OscillatorCount {
            joints,
            given: oscillators.len(),
        });
    }
    let mut genes = oscillators.iter().copied();
    // `map` visits modules in pre-order, children in canonical slot order: body order.
    let root = body.map(&mut |n| {
        if n.kind == ModuleKind::Joint {
            genes.next()
        } else {
            None
        }
    });
    Ok(TreeGenome { root })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::from_json;
    use crate::brain::reference_gait;

    fn gecko() -> BodyTree {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../bodies/gecko.json"))
                .unwrap();
        from_json(&text).unwrap()
    }

    #[test]
    fn genes_follow_body_joint_order() {
        let gait = reference_gait(6);
        let g = from_body(&gecko(), &gait).unwrap();
        let p = decode(&g, 50, false).unwrap();
        assert_eq!(p.body.joint_count(), 6);
        assert_eq!(p.brain, Brain::Oscillators(gait.clone()));
        // The k-th joint of the body carries the k-th oscillator.
        for (k, i) in p.body.joint_indices().enumerate() {
            let node = g.root.at(&p.body.modules()[i].path).unwrap();
            assert_eq!(node.payload, Some(gait[k]));
        }
        assert_eq!(g.root.shape(), gecko());
    }

    #[test]
    fn a_wrong_number_of_genes_is_an_error() {
        assert_eq!(
            from_body(&gecko(), &reference_gait(5)),
            Err(TreeError::OscillatorCount {
                joints: 6,
                given: 5
            })
        );
    }

    #[test]
    fn misplaced_or_bad_genes_are_typed_errors_naming_the_module() {
        let good = from_body(&gecko(), &reference_gait(6)).unwrap();
        let body = decode(&good, 50, false).unwrap().body;
        let path = body.modules()[body.joint_indices().next().unwrap()]
            .path
            .clone();
        let mut missing = good.clone();
        missing.root.at_mut(&path).unwrap().payload = None;
        let err = decode(&missing, 50, false).unwrap_err();
        assert_eq!(
            err,
            TreeError::MissingOscillator {
                path: path_name(&path)
            }
        );

        let mut on_core = good.clone();
        on_core.root.payload = Some(reference_gait(1)[0]);
        assert!(matches!(
            decode(&on_core, 50, false),
            Err(TreeError::UnexpectedOscillator {
                kind: ModuleKind::Core,
                ..
            })
        ));

        let mut out_of_range = good.clone();
        if let Some(o) = out_of_range.root.at_mut(&path).unwrap().payload.as_mut() {
            o.amplitude = f64::INFINITY;
        }
        let err = decode(&out_of_range, 50, false).unwrap_err();
        assert!(matches!(
            err,
            TreeError::BadGene {
                gene: "amplitude",
                ..
            }
        ));
        assert!(err.to_string().contains(&path_name(&path)), "{err}");

        assert!(matches!(
            decode(&good, 12, false),
            Err(TreeError::Body(crate::BodyError::TooManyModules {
                count: 13,
                max: 12
            }))
        ));
    }
}
