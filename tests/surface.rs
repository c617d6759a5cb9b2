//! Iso-surfaces: a sphere's level set (geometry, normals, winding, closedness, area, determinism),
//! edge cases, clipping by a plane, the stepped volume build, and affine fields as a property.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::HashMap;
use std::f64::consts::PI;

use glam::DVec3;
use gpmds::Error;
use gpmds::surface::{TriMesh, Volume, VolumeBuild, level_set};
use proptest::prelude::*;

const CENTRE: DVec3 = DVec3::new(0.05, -0.03, 0.02);
const RADIUS: f64 = 0.6;

/// `|x - c|` on an `n^3` grid over `[-1, 1]^3`.
fn sphere_volume(n: usize) -> Volume {
    Volume::from_fn(DVec3::splat(-1.0), DVec3::splat(1.0), [n; 3], |x| (x - CENTRE).length()).unwrap()
}

fn sphere(n: usize) -> TriMesh {
    level_set(&sphere_volume(n), RADIUS).unwrap()
}

fn corners(mesh: &TriMesh, tri: [u32; 3]) -> [DVec3; 3] {
    tri.map(|v| mesh.positions[v as usize])
}

/// `(b - a) x (c - a)`.
fn face(mesh: &TriMesh, tri: [u32; 3]) -> DVec3 {
    let [a, b, c] = corners(mesh, tri);
    (b - a).cross(c - a)
}

/// How many triangles use each edge `(a, b)`.
type EdgeCounts = HashMap<(u32, u32), usize>;

/// How many triangles use each undirected edge (`a < b`), and each directed edge.
fn edge_uses(mesh: &TriMesh) -> (EdgeCounts, EdgeCounts) {
    let (mut undirected, mut directed) = (HashMap::new(), HashMap::new());
    for &[a, b, c] in &mesh.triangles {
        for (u, w) in [(a, b), (b, c), (c, a)] {
            *undirected.entry((u.min(w), u.max(w))).or_insert(0) += 1;
            *directed.entry((u, w)).or_insert(0) += 1;
        }
    }
    (undirected, directed)
}

/// Asserts the mesh's own conventions: indices in range and distinct, every vertex used, unit and
/// finite normals, and every triangle's winding agreeing with its corners' normals.
fn assert_well_formed(mesh: &TriMesh) {
    assert_eq!(mesh.positions.len(), mesh.normals.len());
    let mut used = vec![false; mesh.positions.len()];
    for &tri in &mesh.triangles {
        let [a, b, c] = tri;
        assert!(a != b && b != c && a != c, "{tri:?}");
        for v in tri {
            used[v as usize] = true;
        }
        let f = face(mesh, tri);
        assert!(f.length() > 0.0, "zero-area triangle {tri:?}");
        for v in tri {
            assert!(f.dot(mesh.normals[v as usize]) > 0.0, "winding disagrees with normal at {v}");
        }
    }
    assert!(used.iter().all(|&u| u), "unused vertex");
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        assert!(p.is_finite() && n.is_finite());
        assert!((n.length() - 1.0).abs() < 1e-12, "normal {n} is not unit");
    }
}

/// Asserts that every edge is shared by exactly two triangles, in opposite directions (a closed,
/// consistently oriented manifold), and returns the Euler characteristic `V - E + F`.
fn assert_closed(mesh: &TriMesh) -> i64 {
    let (undirected, directed) = edge_uses(mesh);
    assert!(undirected.values().all(|&n| n == 2), "an edge is not shared by exactly two triangles");
    assert!(directed.values().all(|&n| n == 1), "inconsistent orientation");
    mesh.positions.len() as i64 - undirected.len() as i64 + mesh.triangles.len() as i64
}

#[test]
fn sphere_vertices_lie_within_0_01_of_the_sphere() {
    let mesh = sphere(24);
    assert!(mesh.triangles.len() > 1000);
    let worst = mesh.positions.iter().map(|p| ((*p - CENTRE).length() - RADIUS).abs()).fold(0.0, f64::max);
    // Linear interpolation of |x - c| along an edge of length h sqrt(3) errs by at most ~3 h^2 / (8 r).
    assert!(worst < 0.01, "worst radial error {worst}");
}

#[test]
fn sphere_normals_are_within_2_degrees_of_radial_and_outward() {
    let mesh = sphere(24);
    let worst = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| n.dot((*p - CENTRE).normalize()).clamp(-1.0, 1.0).acos().to_degrees())
        .fold(0.0, f64::max);
    assert!(worst < 2.0, "worst normal angle {worst} degrees");
}

#[test]
fn sphere_mesh_is_well_formed_and_wound_with_its_normals() {
    let mesh = sphere(24);
    assert_well_formed(&mesh);
    // And outward: the winding's normal points away from the centre.
    for &tri in &mesh.triangles {
        let [a, b, c] = corners(&mesh, tri);
        assert!(face(&mesh, tri).dot((a + b + c) / 3.0 - CENTRE) > 0.0);
    }
}

#[test]
fn sphere_mesh_is_closed_with_euler_characteristic_2() {
    for n in [7, 12, 24] {
        assert_eq!(assert_closed(&sphere(n)), 2, "n = {n}");
    }
}

#[test]
fn sphere_area_is_within_1_percent_of_4_pi_r_squared() {
    let exact = 4.0 * PI * RADIUS * RADIUS;
    let area = sphere(24).area();
    assert!((area / exact - 1.0).abs() < 0.01, "area {area} vs {exact}");
}

#[test]
fn level_set_is_deterministic_and_scales_with_resolution() {
    let (a, b) = (sphere(24), sphere(24));
    assert_eq!(a, b);
    let coarse = sphere(12);
    // Spacing 2/11 against 2/23: (23/11)^2 = 4.4 times the triangles.
    let ratio = a.triangles.len() as f64 / coarse.triangles.len() as f64;
    assert!((3.5..5.5).contains(&ratio), "ratio {ratio}");
    let ratio = a.positions.len() as f64 / coarse.positions.len() as f64;
    assert!((3.5..5.5).contains(&ratio), "vertex ratio {ratio}");
}

#[test]
fn iso_at_a_node_value_keeps_the_sphere_closed() {
    let volume = sphere_volume(12);
    // A node near the radius: the level set passes exactly through it.
    let iso = volume
        .values()
        .iter()
        .copied()
        .min_by(|a, b| (a - RADIUS).abs().total_cmp(&(b - RADIUS).abs()))
        .unwrap();
    let mesh = level_set(&volume, iso).unwrap();
    assert_well_formed(&mesh);
    assert_eq!(assert_closed(&mesh), 2);
    // A node exactly at iso is one vertex, not one per edge through it.
    let at_node = mesh.positions.iter().filter(|p| ((**p - CENTRE).length() - iso).abs() < 1e-15).count();
    assert!(at_node >= 1);
}

#[test]
fn iso_outside_the_value_range_gives_an_empty_mesh() {
    let volume = sphere_volume(10);
    for iso in [-1.0, 0.0, 5.0] {
        let mesh = level_set(&volume, iso).unwrap();
        assert!(mesh.is_empty() && mesh.positions.is_empty() && mesh.bounds().is_none(), "iso {iso}");
    }
}

#[test]
fn a_plane_field_gives_a_flat_mesh_with_x_normals() {
    let (lo, hi) = (DVec3::new(-1.0, -2.0, 0.0), DVec3::new(1.0, 1.0, 0.5));
    let volume = Volume::from_fn(lo, hi, [9, 7, 5], |x| x.x).unwrap();
    let mesh = level_set(&volume, 0.1).unwrap();
    assert_well_formed(&mesh);
    assert!(mesh.positions.iter().all(|p| (p.x - 0.1).abs() < 1e-12));
    assert!(mesh.normals.iter().all(|n| n.abs_diff_eq(DVec3::X, 1e-12)));
    assert!((mesh.area() - 3.0 * 0.5).abs() < 1e-12);
    let (bmin, bmax) = mesh.bounds().unwrap();
    assert!(bmin.abs_diff_eq(DVec3::new(0.1, -2.0, 0.0), 1e-12));
    assert!(bmax.abs_diff_eq(DVec3::new(0.1, 1.0, 0.5), 1e-12));
    // Through a layer of nodes exactly: the faces of the cells below, still flat and +x.
    let on_nodes = level_set(&volume, 0.0).unwrap();
    assert_well_formed(&on_nodes);
    assert!(on_nodes.positions.iter().all(|p| p.x.abs() < 1e-12));
    assert!((on_nodes.area() - 1.5).abs() < 1e-12);
    assert_eq!(on_nodes.positions.len(), 7 * 5);
}

#[test]
fn a_non_finite_iso_is_a_typed_error() {
    let volume = sphere_volume(6);
    for iso in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(level_set(&volume, iso), Err(Error::NonFinite { what: "iso value", .. })));
    }
}

#[test]
fn cells_touching_a_nan_node_are_skipped() {
    let full = sphere_volume(16);
    let mut values = full.values().to_vec();
    // The node nearest the sphere on the +x axis.
    let [nx, ny, _] = full.dims();
    let (i, j, k) = (12, 7, 8);
    let p = full.node(i, j, k);
    assert!(((p - CENTRE).length() - RADIUS).abs() < 0.1, "{p}");
    values[(k * ny + j) * nx + i] = f64::NAN;
    let holed = Volume::new(full.min(), full.max(), full.dims(), values).unwrap();
    let mesh = level_set(&holed, RADIUS).unwrap();
    let whole = level_set(&full, RADIUS).unwrap();
    assert!(!mesh.is_empty() && mesh.triangles.len() < whole.triangles.len());
    assert_well_formed(&mesh);
    // A hole: some edges now have one triangle only, and none lies within the skipped cells' interior
    // next to the NaN node (the eight cells around it span one spacing each way).
    let (undirected, _) = edge_uses(&mesh);
    assert!(undirected.values().any(|&n| n == 1));
    assert!(undirected.values().all(|&n| n <= 2));
    let h = full.spacing().x;
    for &tri in &mesh.triangles {
        let [a, b, c] = corners(&mesh, tri);
        let centroid = (a + b + c) / 3.0;
        assert!((centroid - p).abs().max_element() > 0.5 * h, "triangle next to the NaN node");
    }
}

#[test]
fn clipping_the_sphere_through_its_centre_keeps_the_lower_half() {
    let mesh = sphere(24);
    let half = mesh.clipped(CENTRE, DVec3::Z);
    assert_well_formed(&half);
    assert!(half.positions.iter().all(|p| p.z <= CENTRE.z + 1e-12));
    let ratio = half.area() / mesh.area();
    assert!((ratio - 0.5).abs() < 0.01, "area ratio {ratio}");
    // The cut: edges with one triangle, all on the plane, forming one closed loop.
    let (undirected, _) = edge_uses(&half);
    let boundary: Vec<_> = undirected.iter().filter(|(_, n)| **n == 1).map(|(e, _)| *e).collect();
    assert!(boundary.len() > 20);
    let mut degree: HashMap<u32, usize> = HashMap::new();
    for &(a, b) in &boundary {
        for v in [a, b] {
            assert!((half.positions[v as usize].z - CENTRE.z).abs() < 1e-12);
            *degree.entry(v).or_insert(0) += 1;
        }
    }
    assert!(degree.values().all(|&d| d == 2));
    // Open disc: V - E + F = 1.
    let euler = half.positions.len() as i64 - undirected.len() as i64 + half.triangles.len() as i64;
    assert_eq!(euler, 1);
    let (lo, hi) = half.bounds().unwrap();
    assert!((hi.z - CENTRE.z).abs() < 1e-12 && (lo.z - (CENTRE.z - RADIUS)).abs() < 0.01);
}

#[test]
fn clipping_by_a_plane_that_misses_keeps_all_or_nothing() {
    let mesh = sphere(12);
    assert_eq!(mesh.clipped(DVec3::new(0.0, 0.0, 0.9), DVec3::Z), mesh);
    assert_eq!(mesh.clipped(DVec3::new(0.9, 0.0, 0.0), DVec3::X), mesh);
    let none = mesh.clipped(DVec3::new(0.0, 0.0, -0.9), DVec3::Z);
    assert!(none.is_empty() && none.positions.is_empty());
    assert!(mesh.clipped(DVec3::new(0.0, 0.9, 0.0), -DVec3::Y).is_empty());
}

#[test]
fn volume_build_in_any_chunks_equals_from_fn_bit_for_bit() {
    let (lo, hi, dims) = (DVec3::new(-1.0, -0.5, 0.1), DVec3::new(0.7, 1.3, 0.9), [7, 5, 6]);
    let f = |x: DVec3| (x.x * 3.1).sin() * x.y.exp() / (1.0 + x.z * x.z);
    let batch = Volume::from_fn(lo, hi, dims, f).unwrap();
    for chunk in [1, 7, 1000] {
        let mut build = VolumeBuild::new(lo, hi, dims).unwrap();
        let mut calls = 0;
        let mut last = build.progress();
        while !build.advance(chunk, f) {
            calls += 1;
            assert!(build.progress() > last && build.progress() < 1.0);
            assert_eq!(build.nodes_done(), calls * chunk);
            last = build.progress();
        }
        assert_eq!(build.progress(), 1.0);
        assert_eq!(calls, (7 * 5 * 6_usize).div_ceil(chunk) - 1, "chunk {chunk}");
        let stepped = build.finish().unwrap();
        let bits = |v: &Volume| v.values().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&stepped), bits(&batch), "chunk {chunk}");
        assert_eq!(stepped, batch);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `f(x) = a . x + b` is reproduced exactly by the tetrahedra's linear interpolation: every vertex
    /// lies on the plane `a . x + b = iso` (to 1e-9 of the box size) and every normal is `a / |a|`.
    #[test]
    fn affine_fields_give_planar_meshes(
        a in prop::array::uniform3(-2.0..2.0f64),
        b in -1.0..1.0f64,
        lo in prop::array::uniform3(-3.0..3.0f64),
        size in prop::array::uniform3(0.2..4.0f64),
        dims in prop::array::uniform3(2usize..9),
        u in prop::array::uniform3(0.1..0.9f64),
    ) {
        let a = DVec3::from_array(a);
        prop_assume!(a.length() > 0.1);
        let (lo, size) = (DVec3::from_array(lo), DVec3::from_array(size));
        let volume = Volume::from_fn(lo, lo + size, dims, |x| a.dot(x) + b).unwrap();
        // The field's value at a point inside the box: the plane crosses the interior.
        let iso = a.dot(lo + DVec3::from_array(u) * size) + b;
        let mesh = level_set(&volume, iso).unwrap();
        prop_assert!(!mesh.is_empty());
        let unit = a.normalize();
        let scale = size.max_element();
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            prop_assert!((a.dot(*p) + b - iso).abs() / a.length() < 1e-9 * scale, "vertex {} off the plane", p);
            prop_assert!(n.dot(unit) > 1.0 - 1e-9, "normal {} vs {}", n, unit);
        }
        for &tri in &mesh.triangles {
            prop_assert!(face(&mesh, tri).dot(unit) > 0.0);
        }
    }
}
