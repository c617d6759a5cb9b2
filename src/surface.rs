//! Iso-surfaces of a scalar field sampled on a regular 3-D grid: the level set `{x : f(x) = iso}` of,
//! say, a GP's predictive variance, as a triangle mesh for a 3-D view, and that mesh cut by a plane.
//!
//! * [`Volume`]: the field's values at the nodes of an `nx * ny * nz` grid over a box
//!   ([`VolumeBuild`] evaluates it a bounded number of nodes at a time, for an app that spreads the work
//!   over frames, and gives the blocking [`Volume::from_fn`]'s values bit for bit);
//! * [`level_set`]: marching tetrahedra on that grid, giving a [`TriMesh`] with shared vertices and
//!   per-vertex gradient normals;
//! * [`TriMesh::clipped`]: the part of a mesh on one side of a plane (the slicing plane the user moves).
//!
//! ```
//! use glam::DVec3;
//! use gpmds::surface::{Volume, level_set};
//!
//! let volume = Volume::from_fn(DVec3::splat(-1.0), DVec3::splat(1.0), [16, 16, 16], |x| x.length())?;
//! let sphere = level_set(&volume, 0.5)?;
//! assert!(sphere.positions.iter().all(|p| (p.length() - 0.5).abs() < 0.02));
//! let half = sphere.clipped(DVec3::ZERO, DVec3::Z);
//! assert!(half.positions.iter().all(|p| p.z <= 1e-12));
//! # Ok::<(), gpmds::Error>(())
//! ```

mod march;
mod mesh;
mod volume;

pub use march::level_set;
pub use mesh::TriMesh;
pub use volume::{Volume, VolumeBuild};
