//! Marching tetrahedra: [`level_set`].

use glam::DVec3;

use super::mesh::{MeshBuilder, TriMesh, flat};
use super::volume::Volume;
use crate::error::{Error, Result};

/// Corners of a grid cube by bits: corner `b` is node `(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2 & 1))`.
/// The six tetrahedra share the main diagonal 0-7, one per monotone path 0 -> 7 along the cube's edges
/// (the Kuhn triangulation): every face is split along the diagonal from its lowest to its highest
/// corner, the same from both cubes that share it, so the surface has no cracks between cubes.
const TETRAHEDRA: [[usize; 4]; 6] =
    [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]];

/// A vertex key: the grid edge `(a, b)`, `a < b`, a vertex lies on, or `(a, a)` for a vertex at node `a`
/// itself (whose value is exactly `iso`), shared by every edge through that node.
type Key = (usize, usize);

/// The level set `{x : f(x) = iso}` of the field interpolated linearly over each tetrahedron of the
/// grid, by marching tetrahedra.
///
/// Every cube of the grid is split into six tetrahedra around its main diagonal (consistently between
/// neighbouring cubes); a node counts as *above* when its value is `>= iso` and *below* otherwise, and
/// each tetrahedron with corners on both sides gives one triangle or two (a quad). The result follows
/// the conventions of [`TriMesh`]:
/// * a vertex lies on each grid edge from a below node to an above one, at the linear interpolation
///   `t = (iso - v_below) / (v_above - v_below)`, and is shared by every triangle around that edge (a
///   node exactly at `iso` is one vertex shared by all its edges), so the mesh is a manifold without
///   duplicate vertices, closed wherever the level set stays inside the grid;
/// * its normal is the field's gradient interpolated along the edge, normalised: central differences
///   at the nodes, one-sided at the border or next to a non-finite node; where it vanishes, the mean
///   of the adjacent triangles' normals;
/// * triangles are wound toward the above side of their tetrahedron's linear interpolant, which agrees
///   with the gradient normals wherever the grid resolves the field (they can disagree at a vertex next
///   to a saddle or a feature smaller than a cell);
/// * a triangle flatter than 1e-12 (height over longest edge) is dropped: it needs `iso` within about
///   1e-12 of a node value, relative to the values along an edge, and leaves a gap of that size.
///
/// Cells (cubes) with a NaN or infinite node are skipped, leaving a hole there. Errors:
/// [`Error::NonFinite`] if `iso` is NaN or infinite, [`Error::OutOfRange`] if the mesh would have more
/// than `2^32` vertices. Cost: O(nodes) time (eight values read per cube), memory proportional to the
/// output (vertices, triangles and the edge-to-vertex map).
///
/// ```
/// use glam::DVec3;
/// use gpmds::surface::{Volume, level_set};
///
/// let v = Volume::from_fn(DVec3::ZERO, DVec3::ONE, [5, 5, 5], |p| p.x)?;
/// let plane = level_set(&v, 0.3)?;
/// assert!(plane.positions.iter().all(|p| (p.x - 0.3).abs() < 1e-12));
/// assert!(plane.normals.iter().all(|n| n.abs_diff_eq(DVec3::X, 1e-12)));
/// assert!((plane.area() - 1.0).abs() < 1e-12);
/// assert!(level_set(&v, 2.0)?.is_empty());
/// # Ok::<(), gpmds::Error>(())
/// ```
pub fn level_set(volume: &Volume, iso: f64) -> Result<TriMesh> {
    if !iso.is_finite() {
        return Err(Error::NonFinite { what: "iso value", value: iso });
    }
    let [nx, ny, nz] = volume.dims();
    let values = volume.values();
    let mut march = March { volume, iso, out: MeshBuilder::new(), missing: Vec::new() };
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let node = |b: usize| {
                    let (i, j, k) = (i + (b & 1), j + (b >> 1 & 1), k + (b >> 2 & 1));
                    let index = (k * ny + j) * nx + i;
                    (index, values.get(index).copied().unwrap_or(f64::NAN), [i, j, k])
                };
                let corner: [_; 8] = std::array::from_fn(node);
                if corner.iter().any(|c| !c.1.is_finite()) {
                    continue;
                }
                let above = corner.iter().filter(|c| c.1 >= iso).count();
                if above == 0 || above == 8 {
                    continue;
                }
                let corner = corner.map(|(index, value, [i, j, k])| Node {
                    index,
                    value,
                    position: volume.node(i, j, k),
                });
                for tet in TETRAHEDRA {
                    march.tetrahedron(tet.map(|b| corner[b]))?;
                }
            }
        }
    }
    Ok(march.finish())
}

/// The state of one [`level_set`] run.
struct March<'a> {
    volume: &'a Volume,
    iso: f64,
    out: MeshBuilder<Key>,
    /// Vertices whose gradient vanished, to get the adjacent triangles' mean normal at the end.
    missing: Vec<u32>,
}

/// A grid node of the cube being marched: storage index, (finite) value, position.
#[derive(Debug, Clone, Copy, Default)]
struct Node {
    index: usize,
    value: f64,
    position: DVec3,
}

/// A vertex candidate on the edge from a below node to an above one.
#[derive(Debug, Clone, Copy)]
struct EdgePoint {
    key: Key,
    position: DVec3,
    below: usize,
    above: usize,
    t: f64,
}

impl March<'_> {
    /// The triangles of one tetrahedron.
    fn tetrahedron(&mut self, corners: [Node; 4]) -> Result<()> {
        let (mut up, mut down) = ([Node::default(); 4], [Node::default(); 4]);
        let (mut nu, mut nd) = (0, 0);
        for c in corners {
            if c.value >= self.iso {
                up[nu] = c;
                nu += 1;
            } else {
                down[nd] = c;
                nd += 1;
            }
        }
        let point = |below, above| self.edge_point(below, above);
        match (nd, nu) {
            (3, 1) => {
                let p = up[0];
                self.triangle([point(down[0], p), point(down[1], p), point(down[2], p)], down[0])
            }
            (1, 3) => {
                let r = down[0];
                self.triangle([point(r, up[0]), point(r, up[1]), point(r, up[2])], r)
            }
            (2, 2) => {
                // The quad's corners in cyclic order: consecutive ones share a node of the tetrahedron.
                let (p, q, r, s) = (up[0], up[1], down[0], down[1]);
                let (rp, sp, sq, rq) = (point(r, p), point(s, p), point(s, q), point(r, q));
                self.triangle([rp, sp, sq], r)?;
                self.triangle([rp, sq, rq], r)
            }
            _ => Ok(()),
        }
    }

    /// The vertex candidate on the edge from `below` (value `< iso`) to `above` (value `>= iso`),
    /// computed the same way from every cube around the edge.
    fn edge_point(&self, below: Node, above: Node) -> EdgePoint {
        let (b, a) = (below.index, above.index);
        if above.value == self.iso {
            return EdgePoint { key: (a, a), position: above.position, below: b, above: a, t: 1.0 };
        }
        let t = (self.iso - below.value) / (above.value - below.value);
        let position = below.position + t * (above.position - below.position);
        EdgePoint { key: (b.min(a), b.max(a)), position, below: b, above: a, t }
    }

    /// Adds the triangle through `points`, wound so that node `below` (strictly below `iso`, so
    /// strictly on the triangle's back side within its tetrahedron) is behind it; drops it if flat.
    fn triangle(&mut self, points: [EdgePoint; 3], below: Node) -> Result<()> {
        let [a, mut b, mut c] = points;
        let face = (b.position - a.position).cross(c.position - a.position);
        if face.dot(below.position - a.position) > 0.0 {
            std::mem::swap(&mut b, &mut c);
        }
        if flat([a.key, b.key, c.key], [a.position, b.position, c.position]) {
            return Ok(());
        }
        let volume = self.volume;
        let mut ids = [0; 3];
        for (id, p) in ids.iter_mut().zip([a, b, c]) {
            let fresh = self.out.mesh.positions.len();
            *id = self.out.vertex(p.key, || (p.position, normal(volume, p)))?;
            if *id as usize == fresh && self.out.mesh.normals.get(fresh) == Some(&DVec3::ZERO) {
                self.missing.push(*id);
            }
        }
        self.out.mesh.triangles.push(ids);
        Ok(())
    }

    /// The mesh, with the vertices whose gradient vanished given their triangles' mean normal.
    fn finish(self) -> TriMesh {
        let mut mesh = self.out.finish();
        if self.missing.is_empty() {
            return mesh;
        }
        // Per vertex: the sum of its triangles' unit normals, and the first of them should they cancel.
        let mut sum = vec![(DVec3::ZERO, DVec3::ZERO); mesh.positions.len()];
        for &[a, b, c] in &mesh.triangles {
            let [pa, pb, pc] = [a, b, c].map(|v| mesh.positions[v as usize]);
            let face = (pb - pa).cross(pc - pa).normalize_or_zero();
            for v in [a, b, c] {
                let (total, first) = &mut sum[v as usize];
                *total += face;
                if *first == DVec3::ZERO {
                    *first = face;
                }
            }
        }
        for v in self.missing {
            let (total, first) = sum[v as usize];
            mesh.normals[v as usize] = total.normalize_or(first);
        }
        mesh
    }
}

/// The normalised interpolated gradient at `p`, zero where it vanishes.
fn normal(volume: &Volume, p: EdgePoint) -> DVec3 {
    let ga = gradient(volume, p.above);
    let g = if p.t == 1.0 { ga } else { gradient(volume, p.below).lerp(ga, p.t) };
    g.normalize_or_zero()
}

/// The field's gradient at node `n` by central differences, one-sided where a neighbour is past
/// the border or not finite, zero along an axis with neither neighbour usable.
fn gradient(volume: &Volume, n: usize) -> DVec3 {
    let [nx, ny, _] = volume.dims();
    let ijk = [n % nx, (n / nx) % ny, n / (nx * ny)];
    let h = volume.spacing().to_array();
    let at = |ijk: [usize; 3]| volume.get(ijk[0], ijk[1], ijk[2]).filter(|v| v.is_finite());
    let v0 = at(ijk).unwrap_or(f64::NAN);
    let derivative = |axis: usize| {
        let mut lo = ijk;
        let mut hi = ijk;
        hi[axis] += 1;
        let before = ijk[axis].checked_sub(1).and_then(|m| {
            lo[axis] = m;
            at(lo)
        });
        match (before, at(hi)) {
            (Some(l), Some(r)) => (r - l) / (2.0 * h[axis]),
            (None, Some(r)) => (r - v0) / h[axis],
            (Some(l), None) => (v0 - l) / h[axis],
            (None, None) => 0.0,
        }
    };
    DVec3::new(derivative(0), derivative(1), derivative(2))
}
