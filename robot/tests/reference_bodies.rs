//! The traits of the reference robots in `bodies/`, computed by hand from their files.

use robot::{Body, Morphology, body};

fn morphology(name: &str) -> Morphology {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let tree = body::from_json(&text).unwrap();
    // The file format round-trips exactly.
    assert_eq!(body::from_json(&body::to_json(&tree)).unwrap(), tree);
    Morphology::of(&Body::build(&tree).unwrap())
}

#[test]
fn gecko() {
    let m = morphology("gecko");
    assert_eq!(
        (m.size, m.joints, m.bricks, m.extent),
        (13, 6, 6, [5, 5, 1])
    );
    assert_eq!(m.proportion, 1.0);
    assert_eq!(m.coverage, 13.0 / 25.0);
    // Four feet; limit for 13 modules is 2*2 + 1 + 4 = 9.
    assert_eq!(m.limbs, 4.0 / 9.0);
}

#[test]
fn spider() {
    let m = morphology("spider");
    // Four straight legs of joint, brick, joint, brick.
    assert_eq!(
        (m.size, m.joints, m.bricks, m.extent),
        (17, 8, 8, [9, 9, 1])
    );
    assert_eq!(m.coverage, 17.0 / 81.0);
    assert_eq!(m.limbs, 4.0 / 12.0);
    assert_eq!(m.symmetry, 1.0);
}

#[test]
fn snake() {
    let m = morphology("snake");
    assert_eq!(
        (m.size, m.joints, m.bricks, m.extent),
        (16, 8, 7, [1, 16, 1])
    );
    assert_eq!(m.proportion, 1.0 / 16.0);
    assert_eq!(m.coverage, 1.0);
    assert_eq!(m.limbs, 1.0 / 11.0);
}

#[test]
fn ant() {
    let m = morphology("ant");
    assert_eq!(
        (m.size, m.joints, m.bricks, m.extent),
        (17, 8, 8, [5, 5, 1])
    );
    assert_eq!(m.coverage, 17.0 / 25.0);
    assert_eq!(m.limbs, 6.0 / 12.0);
}
