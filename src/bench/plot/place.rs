//! Label placement for the bench plot: each label goes beside its point, or farther out with a
//! leader line, where it overlaps no other label and no marker, stays inside the plot area and,
//! where it can, crosses no line of the plot.

/// A box in pixels, half-open: `x0..x1` by `y0..y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge (excluded).
    pub x1: i32,
    /// Bottom edge (excluded).
    pub y1: i32,
}

/// A pixel position.
pub type Px = (i32, i32);

impl Rect {
    /// The square of half-side `r` around `p`.
    pub fn around(p: Px, r: i32) -> Rect {
        Rect {
            x0: p.0 - r,
            y0: p.1 - r,
            x1: p.0 + r + 1,
            y1: p.1 + r + 1,
        }
    }

    /// Whether the two boxes share a pixel.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.y0 >= o.y0 && self.x1 <= o.x1 && self.y1 <= o.y1
    }

    /// Whether the segment `a`-`b` passes through the box (Liang-Barsky clipping: something of
    /// the segment is left after clipping it to the box).
    fn crosses(&self, a: Px, b: Px) -> bool {
        let (x, y) = (f64::from(a.0), f64::from(a.1));
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, x - f64::from(self.x0)),
            (dx, f64::from(self.x1) - x),
            (-dy, y - f64::from(self.y0)),
            (dy, f64::from(self.y1) - y),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        t0 <= t1
    }

    /// The point of the box nearest to `p`: where a leader line from `p` ends.
    pub fn nearest(&self, p: Px) -> Px {
        (
            p.0.clamp(self.x0, self.x1 - 1),
            p.1.clamp(self.y0, self.y1 - 1),
        )
    }
}

/// What a label must keep clear of, besides the other labels.
#[derive(Clone, Debug, Default)]
pub struct Obstacles {
    /// The markers of the points.
    pub markers: Vec<Rect>,
    /// The lines joining points (avoided where some other place is free).
    pub segments: Vec<(Px, Px)>,
}

/// Distances from the marker's edge tried in turn; past the first, a leader line is drawn.
const GAPS: [i32; 9] = [3, 10, 20, 32, 46, 62, 80, 100, 125];

/// Half the side of a marker's box, which labels keep clear of.
pub const MARKER: i32 = 5;

/// The box of a `w` x `h` label on the side `dir` (a unit step, diagonals included) of `p`,
/// `gap` pixels beyond the marker.
fn candidate(p: Px, (w, h): Px, dir: Px, gap: i32) -> Rect {
    let d = MARKER + gap;
    // Diagonals step less along each axis, so that the corner is about `d` away.
    let d = if dir.0 != 0 && dir.1 != 0 {
        d * 7 / 10
    } else {
        d
    };
    let x0 = match dir.0 {
        1 => p.0 + d,
        -1 => p.0 - d - w,
        _ => p.0 - w / 2,
    };
    let y0 = match dir.1 {
        1 => p.1 + d,
        -1 => p.1 - d - h,
        _ => p.1 - h / 2,
    };
    Rect {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    }
}

/// Right first (where a reader looks for a point's label), then the other sides.
const DIRECTIONS: [Px; 8] = [
    (1, 0),
    (1, -1),
    (1, 1),
    (0, -1),
    (0, 1),
    (-1, 0),
    (-1, -1),
    (-1, 1),
];

/// Where each label goes: label `i`, `sizes[i]` pixels large, beside `anchors[i]`, inside
/// `area`, overlapping no label placed before it and no marker, and crossing no line unless
/// no other place is free (a leader line from an earlier label counts as a line). `None` where
/// no place within reach is free.
pub fn place(anchors: &[Px], sizes: &[Px], obstacles: &Obstacles, area: Rect) -> Vec<Option<Rect>> {
    let mut placed: Vec<Rect> = Vec::new();
    let mut segments = obstacles.segments.clone();
    let mut out = Vec::with_capacity(anchors.len());
    for (&p, &size) in anchors.iter().zip(sizes) {
        let free = |r: &Rect, segments: &[(Px, Px)], avoid_lines: bool| {
            let crosses_line = avoid_lines && segments.iter().any(|&(a, b)| r.crosses(a, b));
            r.inside(&area)
                && !placed.iter().any(|o| o.overlaps(r))
                && !obstacles.markers.iter().any(|m| m.overlaps(r))
                && !crosses_line
        };
        let found = [true, false].into_iter().find_map(|avoid_lines| {
            GAPS.iter().enumerate().find_map(|(ring, &gap)| {
                DIRECTIONS
                    .iter()
                    .map(|&dir| candidate(p, size, dir, gap))
                    .find(|r| free(r, &segments, avoid_lines))
                    .map(|r| (ring, r))
            })
        });
        if let Some((ring, r)) = found {
            if ring > 0 {
                segments.push((p, r.nearest(p)));
            }
            placed.push(r);
        }
        out.push(found.map(|(_, r)| r));
    }
    out
}

/// Whether the label at `r` for the point `p` sits away from it, so needs a leader line.
pub fn needs_leader(r: &Rect, p: Px) -> bool {
    let n = r.nearest(p);
    (n.0 - p.0).abs().max((n.1 - p.1).abs()) > MARKER + GAPS[0] + 1
}

/// Whether any two of the boxes overlap.
#[cfg(test)]
pub fn any_overlap(boxes: &[Rect]) -> bool {
    boxes
        .iter()
        .enumerate()
        .any(|(i, a)| boxes[i + 1..].iter().any(|b| a.overlaps(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const AREA: Rect = Rect {
        x0: 0,
        y0: 0,
        x1: 600,
        y1: 400,
    };

    /// Twelve points nearly on top of each other, as the numerics family puts them.
    fn crowd() -> (Vec<Px>, Vec<Px>, Obstacles) {
        let anchors: Vec<Px> = (0..12).map(|i| (200 + i % 3, 300 - i / 4)).collect();
        let sizes = vec![(90, 14); anchors.len()];
        let obstacles = Obstacles {
            markers: anchors.iter().map(|&p| Rect::around(p, MARKER)).collect(),
            segments: vec![((0, 380), (590, 10))],
        };
        (anchors, sizes, obstacles)
    }

    #[test]
    fn crowded_labels_get_boxes_that_overlap_nothing() {
        let (anchors, sizes, obstacles) = crowd();
        let boxes: Vec<Rect> = place(&anchors, &sizes, &obstacles, AREA)
            .into_iter()
            .map(|b| b.expect("room for every label"))
            .collect();
        assert!(!any_overlap(&boxes), "{boxes:?}");
        for (b, &s) in boxes.iter().zip(&sizes) {
            assert!(b.inside(&AREA));
            assert_eq!((b.x1 - b.x0, b.y1 - b.y0), s);
            assert!(!obstacles.markers.iter().any(|m| m.overlaps(b)), "{b:?}");
            let (a, z) = obstacles.segments[0];
            assert!(!b.crosses(a, z), "{b:?} crosses the line");
        }
        // The first label sits right beside its point, with no leader line.
        assert!(!needs_leader(&boxes[0], anchors[0]));
        // Negative control: every label at its first choice, beside its point, overlaps.
        let naive: Vec<Rect> = anchors
            .iter()
            .zip(&sizes)
            .map(|(&p, &s)| candidate(p, s, DIRECTIONS[0], GAPS[0]))
            .collect();
        assert!(any_overlap(&naive));
    }

    #[test]
    fn a_label_with_no_room_is_left_out_rather_than_overlapped() {
        let small = Rect {
            x0: 0,
            y0: 0,
            x1: 60,
            y1: 30,
        };
        let got = place(&[(30, 15)], &[(200, 14)], &Obstacles::default(), small);
        assert_eq!(got, vec![None]);
    }

    #[test]
    fn a_segment_through_a_box_crosses_it_and_one_beside_it_does_not() {
        let r = Rect {
            x0: 10,
            y0: 10,
            x1: 20,
            y1: 20,
        };
        assert!(r.crosses((0, 0), (30, 30)));
        assert!(r.crosses((12, 12), (13, 13)));
        assert!(!r.crosses((0, 25), (30, 25)));
        assert!(!r.crosses((0, 0), (30, 5)));
    }
}
