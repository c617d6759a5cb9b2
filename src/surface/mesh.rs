//! [`TriMesh`], its clipping by a plane, and the vertex-sharing builder both constructions use.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use glam::DVec3;

use crate::error::{Error, Result};

/// An indexed triangle mesh with one unit normal per vertex.
///
/// Conventions (kept by [`level_set`](super::level_set) and [`TriMesh::clipped`]):
/// * `positions`, `normals` have one entry per vertex; every `triangles` entry holds three distinct
///   indices into them, and every vertex is used by some triangle;
/// * a vertex normal points toward the side where the field is *above* the iso value;
/// * each triangle `[a, b, c]` is wound counter-clockwise seen from the side its normals point to:
///   `(b - a).cross(c - a)` points the same way as the normals of its corners.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Unit vertex normals, same length as `positions`.
    pub normals: Vec<DVec3>,
    /// Vertex indices of each triangle, counter-clockwise seen from the normals' side.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The smallest axis-aligned box `(min, max)` holding every vertex, `None` without vertices. O(V).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))))
    }

    /// The total area `sum |(b - a) x (c - a)| / 2` over the triangles (indices past the end count
    /// as nothing). O(F).
    pub fn area(&self) -> f64 {
        let at = |i: u32| self.positions.get(i as usize).copied();
        let area = |&[a, b, c]: &[u32; 3]| {
            let (a, b, c) = (at(a)?, at(b)?, at(c)?);
            Some(0.5 * (b - a).cross(c - a).length())
        };
        self.triangles.iter().filter_map(area).sum()
    }

    /// The part of the mesh in the closed half-space `(x - point) . normal <= 0`: triangles inside are
    /// kept as they are, triangles outside dropped, and triangles that cross the plane cut exactly at
    /// it, the new vertices and their normals interpolated linearly along the cut edges (normals
    /// re-normalised). A cut edge gives one vertex shared by both its triangles, so the result is a
    /// manifold wherever the mesh was, with the conventions of [`TriMesh`] (a piece flatter than
    /// about 1e-12 of its size, from a vertex within rounding of the plane, is dropped). A mesh
    /// entirely inside comes back equal (if it has no flat triangles); a zero `normal` keeps everything, a non-finite `point` or
    /// `normal` nothing. Vertices are renumbered in order of first use (a result that would pass 2^32
    /// vertices stops there). O(V + F) time and memory.
    pub fn clipped(&self, point: DVec3, normal: DVec3) -> TriMesh {
        if !(point.is_finite() && normal.is_finite()) {
            return TriMesh::default();
        }
        let distance: Vec<f64> = self.positions.iter().map(|&p| (p - point).dot(normal)).collect();
        let mut out = MeshBuilder::new();
        for &tri in &self.triangles {
            let Some((polygon, len)) = self.clip_triangle(tri, &distance) else { continue };
            for k in 1..len.saturating_sub(1) {
                let [a, b, c] = [polygon[0], polygon[k], polygon[k + 1]];
                if flat([a.key, b.key, c.key], [a.position, b.position, c.position]) {
                    continue;
                }
                let mut ids = [0; 3];
                for (id, p) in ids.iter_mut().zip([a, b, c]) {
                    match out.vertex(p.key, || (p.position, p.normal)) {
                        Ok(v) => *id = v,
                        // Only past 2^32 vertices: stop there, as documented.
                        Err(_) => return out.finish(),
                    }
                }
                out.mesh.triangles.push(ids);
            }
        }
        out.finish()
    }

    /// Sutherland-Hodgman against the one plane: the inside corners of `tri` in order (`distance <= 0`),
    /// with the crossing point of every edge that leaves or enters the half-space; 0, 3 or 4 corners
    /// (the first `len`). `None` for an index past the end.
    fn clip_triangle(&self, tri: [u32; 3], distance: &[f64]) -> Option<([ClipPoint; 4], usize)> {
        let mut polygon = [ClipPoint::default(); 4];
        let mut len = 0;
        let mut push = |p: ClipPoint| {
            if let Some(slot) = polygon.get_mut(len) {
                *slot = p;
                len += 1;
            }
        };
        for e in 0..3 {
            let (u, w) = (tri[e], tri[(e + 1) % 3]);
            let (du, dw) = (*distance.get(u as usize)?, *distance.get(w as usize)?);
            if du <= 0.0 {
                push(self.clip_point(u, u, 0.0)?);
            }
            if (du <= 0.0) != (dw <= 0.0) {
                let ((i, di), (o, d_o)) = if du <= 0.0 { ((u, du), (w, dw)) } else { ((w, dw), (u, du)) };
                push(self.clip_point(i, o, di / (di - d_o))?);
            }
        }
        Some((polygon, len))
    }

    /// The point at fraction `t` from vertex `i` (inside) to `o` (outside), keyed by that edge, or by
    /// `i` itself at `t = 0`; `None` for an index past the end.
    fn clip_point(&self, i: u32, o: u32, t: f64) -> Option<ClipPoint> {
        let (pi, ni) = (*self.positions.get(i as usize)?, *self.normals.get(i as usize)?);
        if t == 0.0 {
            return Some(ClipPoint { key: (i, i), position: pi, normal: ni });
        }
        let (po, no) = (*self.positions.get(o as usize)?, *self.normals.get(o as usize)?);
        let normal = (ni + t * (no - ni)).normalize_or(ni);
        Some(ClipPoint { key: (i.min(o), i.max(o)), position: pi + t * (po - pi), normal })
    }
}

/// A corner of a clipped polygon: an original vertex (key `(v, v)`) or a point on an edge.
#[derive(Debug, Clone, Copy, Default)]
struct ClipPoint {
    key: (u32, u32),
    position: DVec3,
    normal: DVec3,
}

/// Whether a triangle is degenerate: two corners are the same vertex, or it is flatter than 1e-12
/// (`|(b - a) x (c - a)| <= 1e-12 * longest edge^2`, which includes three coincident corners).
pub(super) fn flat<K: PartialEq>(keys: [K; 3], [a, b, c]: [DVec3; 3]) -> bool {
    if keys[0] == keys[1] || keys[1] == keys[2] || keys[0] == keys[2] {
        return true;
    }
    let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
    (b - a).cross(c - a).length() <= 1e-12 * longest
}

/// A mesh under construction whose vertices are looked up by a key (the grid or mesh edge they lie
/// on), so that every triangle touching an edge uses the same vertex.
pub(super) struct MeshBuilder<K> {
    pub(super) mesh: TriMesh,
    index: HashMap<K, u32, BuildHasherDefault<KeyHasher>>,
}

/// The multiply-rotate hash of rustc's `FxHasher`, for the builders' integer keys: several times
/// faster than the default SipHash here, and the keys are not attacker-chosen (the output does not
/// depend on the hasher: vertices are numbered in order of first use).
#[derive(Debug, Default)]
pub(super) struct KeyHasher(u64);

impl KeyHasher {
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl Hasher for KeyHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.add(u64::from(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.add(u64::from(n));
    }

    fn write_usize(&mut self, n: usize) {
        self.add(n as u64);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

impl<K: Hash + Eq> MeshBuilder<K> {
    pub(super) fn new() -> Self {
        Self { mesh: TriMesh::default(), index: HashMap::default() }
    }

    /// The index of the vertex with `key`, made by `make` (position, normal) on first use. Errors:
    /// [`Error::OutOfRange`] once the vertex count would not fit in `u32`.
    pub(super) fn vertex(&mut self, key: K, make: impl FnOnce() -> (DVec3, DVec3)) -> Result<u32> {
        if let Some(&v) = self.index.get(&key) {
            return Ok(v);
        }
        let len = self.mesh.positions.len();
        let v = u32::try_from(len).map_err(|_| Error::OutOfRange {
            what: "mesh vertex count",
            value: len as f64,
            allowed: "at most 2^32 vertices (u32 indices)",
        })?;
        let (position, normal) = make();
        self.mesh.positions.push(position);
        self.mesh.normals.push(normal);
        self.index.insert(key, v);
        Ok(v)
    }

    pub(super) fn finish(self) -> TriMesh {
        self.mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit square in z = 0 as two triangles, normals +z.
    fn square() -> TriMesh {
        TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            normals: vec![DVec3::Z; 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn bounds_and_area() {
        let m = square();
        assert_eq!(m.bounds(), Some((DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0))));
        assert!((m.area() - 1.0).abs() < 1e-15);
        assert_eq!(TriMesh::default().bounds(), None);
        assert!(TriMesh::default().is_empty());
    }

    #[test]
    fn clipping_cuts_at_the_plane_and_shares_cut_vertices() {
        let m = square();
        let left = m.clipped(DVec3::new(0.25, 0.0, 0.0), DVec3::X);
        assert!((left.area() - 0.25).abs() < 1e-12);
        assert!(left.positions.iter().all(|p| p.x <= 0.25 + 1e-15));
        // Corners (0,0), (0,1) and cuts at (0.25,0), (0.25,0.25) on the diagonal, (0.25,1): 5 vertices.
        assert_eq!(left.positions.len(), 5);
        for &[a, b, c] in &left.triangles {
            let [a, b, c] = [a, b, c].map(|v| left.positions[v as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
        assert_eq!(m.clipped(DVec3::new(2.0, 0.0, 0.0), DVec3::X), m);
        assert!(m.clipped(DVec3::new(-1.0, 0.0, 0.0), DVec3::X).is_empty());
        assert_eq!(m.clipped(DVec3::ZERO, DVec3::ZERO), m);
        assert!(m.clipped(DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)).is_empty());
    }

    #[test]
    fn a_cut_through_a_vertex_reuses_it() {
        let m = square();
        let cut = m.clipped(DVec3::ZERO, DVec3::new(1.0, -1.0, 0.0));
        // The diagonal y = x passes through vertices 0 and 2: only the upper triangle is left.
        assert_eq!(cut.triangles.len(), 1);
        assert_eq!(cut.positions.len(), 3);
    }
}
