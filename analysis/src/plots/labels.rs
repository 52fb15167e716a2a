//! Where the names of marked points go: points that coincide on the picture share one ring and one name,
//! and each name is put at the first place around its ring that overlaps no other name, no other ring and
//! no edge of the plot.

/// A rectangle in pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl Rect {
    fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    fn inside(&self, o: &Rect) -> bool {
        self.x >= o.x
            && self.y >= o.y
            && self.x + self.w <= o.x + o.w
            && self.y + self.h <= o.y + o.h
    }
}

/// A ring and its name, placed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Placed {
    /// The ring's centre.
    pub ring: (i32, i32),
    /// The names of every point under the ring, joined.
    pub text: String,
    /// Where the name is written.
    pub text_box: Rect,
}

/// Radius of a ring in pixels; points closer than this share one.
pub(crate) const RING: i32 = 6;
/// Space between a ring and its name.
const GAP: i32 = 4;

/// Places the names of `points` (pixel position, name), measured by `measure`, inside `plot`.
pub(crate) fn place(
    points: &[((i32, i32), String)],
    measure: impl Fn(&str) -> (i32, i32),
    plot: Rect,
) -> Vec<Placed> {
    let groups = merge_coinciding(points);
    let rings: Vec<Rect> = groups.iter().map(|(c, _)| ring_box(*c)).collect();
    let mut placed: Vec<Placed> = Vec::new();
    for (k, (centre, text)) in groups.iter().enumerate() {
        let (w, h) = measure(text);
        let clashes = |r: &Rect| {
            let names = placed.iter().filter(|p| p.text_box.overlaps(r)).count();
            let others = rings
                .iter()
                .enumerate()
                .filter(|(j, ring)| *j != k && ring.overlaps(r))
                .count();
            names + others + usize::from(!r.inside(&plot))
        };
        let candidates = candidates(*centre, w, h);
        let best = candidates
            .iter()
            .find(|r| clashes(r) == 0)
            .or_else(|| candidates.iter().min_by_key(|r| clashes(r)))
            .copied()
            .unwrap_or(candidates[0]);
        placed.push(Placed {
            ring: *centre,
            text: text.clone(),
            text_box: best,
        });
    }
    placed
}

/// Points within a ring's radius of the first of a group join it, their names joined in order.
fn merge_coinciding(points: &[((i32, i32), String)]) -> Vec<((i32, i32), String)> {
    let mut groups: Vec<((i32, i32), String)> = Vec::new();
    for ((x, y), name) in points {
        let near = |(gx, gy): (i32, i32)| (gx - x).abs() <= RING && (gy - y).abs() <= RING;
        match groups.iter_mut().find(|(c, _)| near(*c)) {
            Some((_, names)) => {
                if !names.split(", ").any(|n| n == name) {
                    names.push_str(", ");
                    names.push_str(name);
                }
            }
            None => groups.push(((*x, *y), name.clone())),
        }
    }
    groups
}

fn ring_box((x, y): (i32, i32)) -> Rect {
    Rect {
        x: x - RING - 1,
        y: y - RING - 1,
        w: 2 * RING + 2,
        h: 2 * RING + 2,
    }
}

/// The places tried for a name of size (w, h) beside a ring at (x, y), nearest first: right, left, above,
/// below, then the four diagonals, then rows further up and down on either side.
fn candidates((x, y): (i32, i32), w: i32, h: i32) -> Vec<Rect> {
    let d = RING + GAP;
    let at = |x0: i32, y0: i32| Rect { x: x0, y: y0, w, h };
    let mut out = vec![
        at(x + d, y - h / 2),
        at(x - d - w, y - h / 2),
        at(x - w / 2, y - d - h),
        at(x - w / 2, y + d),
        at(x + d, y - d - h),
        at(x - d - w, y - d - h),
        at(x + d, y + d),
        at(x - d - w, y + d),
    ];
    for k in 1..=4 {
        let dy = k * (h + 2);
        for (x0, y0) in [
            (x + d, y - h / 2 - dy),
            (x + d, y - h / 2 + dy),
            (x - d - w, y - h / 2 - dy),
            (x - d - w, y - h / 2 + dy),
        ] {
            out.push(at(x0, y0));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLOT: Rect = Rect {
        x: 0,
        y: 0,
        w: 500,
        h: 500,
    };

    fn measure(t: &str) -> (i32, i32) {
        (8 * t.len() as i32, 14)
    }

    fn named(points: &[(i32, i32)]) -> Vec<((i32, i32), String)> {
        points
            .iter()
            .enumerate()
            .map(|(k, p)| (*p, format!("#{}", 100 + k)))
            .collect()
    }

    fn no_collisions(placed: &[Placed]) {
        for (i, a) in placed.iter().enumerate() {
            assert!(a.text_box.inside(&PLOT), "{a:?} leaves the plot");
            for (j, b) in placed.iter().enumerate() {
                if i != j {
                    assert!(!a.text_box.overlaps(&b.text_box), "{a:?} on {b:?}");
                    assert!(
                        !a.text_box.overlaps(&ring_box(b.ring)),
                        "{a:?} on {b:?}'s ring"
                    );
                }
            }
        }
    }

    #[test]
    fn coinciding_points_share_one_ring_and_one_name() {
        let placed = place(&named(&[(10, 490), (11, 489), (10, 490)]), measure, PLOT);
        assert_eq!(placed.len(), 1);
        assert_eq!(placed[0].text, "#100, #101, #102");
        no_collisions(&placed);
    }

    #[test]
    fn the_same_name_twice_is_written_once() {
        let points = vec![((50, 50), "#7".to_string()), ((50, 51), "#7".to_string())];
        assert_eq!(place(&points, measure, PLOT)[0].text, "#7");
    }

    #[test]
    fn names_of_near_points_overlap_no_name_and_no_ring() {
        // A tight cluster, a pair at the right edge and one at the bottom.
        let points = [
            (200, 200),
            (215, 200),
            (200, 214),
            (230, 210),
            (490, 250),
            (490, 265),
            (250, 495),
        ];
        no_collisions(&place(&named(&points), measure, PLOT));
    }

    #[test]
    fn a_lone_point_is_named_to_its_right() {
        let placed = place(&named(&[(100, 100)]), measure, PLOT);
        assert_eq!(placed[0].text_box.x, 100 + RING + GAP);
        assert_eq!(placed[0].text_box.y, 100 - 7);
    }
}
