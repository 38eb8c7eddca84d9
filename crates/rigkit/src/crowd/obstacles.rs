//! Static obstacles: closed polygons and open polylines, stored as one ring of vertices each.
//!
//! Every obstacle is a loop of directed edges with the free space on the right (counter-clockwise
//! polygons). An open polyline becomes the loop that walks it forward and back, so each side of
//! it is an edge facing outward and its two ends are convex corners: one representation, one
//! avoidance routine for both.

use glam::Vec2;

use crate::{Error, Result};

/// Static obstacles as loops and polylines of vertices, in RVO2's layout.
#[derive(Clone, Debug, Default)]
pub struct Obstacles {
    /// Vertex positions, metres.
    pub point: Vec<Vec2>,
    /// Index of the next vertex of the loop (the edge `i -> next[i]`).
    pub next: Vec<u32>,
    /// Index of the previous vertex of the loop (the edge `prev[i] -> i`).
    pub prev: Vec<u32>,
    /// Unit direction of the edge leaving vertex `i`.
    pub direction: Vec<Vec2>,
    /// Whether the corner at vertex `i` bulges into free space.
    pub convex: Vec<bool>,
    /// The obstacles as given: vertex list and whether it is closed (drawing, containment).
    pub shapes: Vec<(Vec<Vec2>, bool)>,
}

fn signed_area(v: &[Vec2]) -> f32 {
    (0..v.len())
        .map(|i| v[i].perp_dot(v[(i + 1) % v.len()]))
        .sum::<f32>()
        * 0.5
}

impl Obstacles {
    /// Whether there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.point.is_empty()
    }

    /// Adds a closed polygon (either winding; stored counter-clockwise).
    pub fn add_polygon(&mut self, vertices: &[Vec2]) -> Result<()> {
        check(vertices, 3, "polygon")?;
        self.shapes.push((vertices.to_vec(), true));
        let mut ring = vertices.to_vec();
        if signed_area(&ring) < 0.0 {
            ring.reverse();
        }
        self.add_ring(&ring);
        Ok(())
    }

    /// Adds an open polyline (a wall, a fence) that agents avoid from both sides.
    pub fn add_polyline(&mut self, vertices: &[Vec2]) -> Result<()> {
        check(vertices, 2, "polyline")?;
        self.shapes.push((vertices.to_vec(), false));
        let n = vertices.len();
        let mut ring = vertices.to_vec();
        ring.extend(vertices[1..n - 1].iter().rev());
        self.add_ring(&ring);
        Ok(())
    }

    fn add_ring(&mut self, ring: &[Vec2]) {
        let base = self.point.len() as u32;
        let n = ring.len();
        for i in 0..n {
            let (p, q, r) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            self.point.push(q);
            self.next.push(base + ((i + 1) % n) as u32);
            self.prev.push(base + ((i + n - 1) % n) as u32);
            self.direction.push((r - q).normalize_or_zero());
            // Left turn (or straight) at q seen from p: the corner is convex.
            self.convex.push(n == 2 || (q - p).perp_dot(r - q) >= 0.0);
        }
    }

    /// Whether `p` lies inside one of the closed polygons (even-odd rule).
    pub fn contains(&self, p: Vec2) -> bool {
        self.shapes
            .iter()
            .filter(|(_, closed)| *closed)
            .any(|(v, _)| {
                let mut inside = false;
                for i in 0..v.len() {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    if (a.y > p.y) != (b.y > p.y)
                        && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x)
                    {
                        inside = !inside;
                    }
                }
                inside
            })
    }

    /// Distance from `p` to the nearest obstacle edge (infinite with no obstacles).
    pub fn distance(&self, p: Vec2) -> f32 {
        (0..self.point.len())
            .map(|i| segment_distance_sq(p, self.point[i], self.point[self.next[i] as usize]))
            .fold(f32::INFINITY, f32::min)
            .sqrt()
    }
}

fn check(vertices: &[Vec2], min: usize, what: &str) -> Result<()> {
    if vertices.len() < min {
        return Err(Error::invalid(
            what,
            format!("needs at least {min} vertices, got {}", vertices.len()),
        ));
    }
    if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            format!("{what} vertex {i}"),
            "is not finite",
        ));
    }
    for i in 0..vertices.len() - 1 {
        if vertices[i] == vertices[i + 1] {
            return Err(Error::invalid(
                format!("{what} vertex {}", i + 1),
                "repeats the previous vertex",
            ));
        }
    }
    Ok(())
}

/// Squared distance from `p` to the segment `a`–`b`.
#[inline]
pub fn segment_distance_sq(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let len_sq = ab.length_squared();
    let t = if len_sq > 0.0 {
        ((p - a).dot(ab) / len_sq).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).length_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winding_convexity_and_containment() {
        let mut o = Obstacles::default();
        // Clockwise square: stored counter-clockwise, all corners convex.
        let sq = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
        ];
        o.add_polygon(&sq).unwrap();
        assert!(o.convex.iter().all(|&c| c));
        assert!(signed_area(&o.point) > 0.0);
        assert!(o.contains(Vec2::new(0.5, 0.5)) && !o.contains(Vec2::new(1.5, 0.5)));
        // An L-shaped wall: the bend is convex on one side, concave on the other.
        o.add_polyline(&[
            Vec2::new(5.0, 0.0),
            Vec2::new(6.0, 0.0),
            Vec2::new(6.0, 1.0),
        ])
        .unwrap();
        assert_eq!(o.point.len(), 8);
        assert_eq!(o.convex[4..].iter().filter(|&&c| !c).count(), 1);
        assert!((o.distance(Vec2::new(6.5, 0.5)) - 0.5).abs() < 1e-6);
        assert!(o.add_polygon(&[Vec2::ZERO, Vec2::X]).is_err());
        assert!(o.add_polyline(&[Vec2::ZERO, Vec2::ZERO]).is_err());
        assert!(o
            .add_polyline(&[Vec2::ZERO, Vec2::new(f32::NAN, 0.0)])
            .is_err());
    }
}
