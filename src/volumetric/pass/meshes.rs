//! The meshes an engine inserts, updates and removes in a [`VolumetricShadowPass`]: slot ids
//! with generations (`gpu::slots`), the edge adjacency built once per upload, the GPU buffers
//! rewritten in place when the sizes match, and, on an update, the plan's cached shadow map and
//! shadow volumes forgotten (they were made from the old geometry under the same id); and
//! meshes whose vertices are in the engine's buffer ([`VolumetricBufferMesh`]). Per-frame
//! motion needs none of this: an [`Occluder`](crate::volumetric::Occluder)'s transform is read every frame.

use super::VolumetricShadowPass;
use crate::Error;
use crate::scene::{Mesh, check_buffer_bounds, check_buffer_indices};
use crate::volumetric::plan::ShadowCaster;
use crate::volumetric::{MeshId, VolumetricBufferMesh};
use glam::Vec3;

/// What a removed mesh's slot holds until it is reused: one degenerate triangle.
fn placeholder() -> ShadowCaster {
    let mesh = Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1, 2]).expect("one triangle is a mesh");
    ShadowCaster::owned(&mesh)
}

fn invalid(reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name: "mesh",
        reason: reason.into(),
    }
}

impl VolumetricShadowPass {
    /// Uploads a shadow-casting mesh and builds its edge adjacency (once per upload). A slot
    /// freed by [`remove_mesh`](Self::remove_mesh) is reused, under a new id.
    pub fn insert_mesh(&mut self, device: &wgpu::Device, mesh: &Mesh) -> MeshId {
        let (id, s) = self.place(ShadowCaster::owned(mesh));
        self.meshes.put_mesh(device, s, mesh);
        id
    }

    /// Inserts a shadow-casting mesh whose vertices live in a buffer **the engine owns and
    /// writes** (skinning on the engine's side, e.g. a compute shader that poses the mesh every
    /// frame): the shadow maps draw from it at its own stride, so nothing is copied; the pass
    /// keeps a handle to the buffer and its own index buffer. One buffer can feed this pass and
    /// [`EnvShadowPass::insert_buffer_mesh`](crate::env::EnvShadowPass::insert_buffer_mesh).
    ///
    /// The CPU never sees these vertices, so the hybrid, which builds its shadow volumes from
    /// triangles on the CPU, cannot run on a frame that draws the mesh: such a frame uses the
    /// light volume where it can run ([`Method::LightVolume`](crate::volumetric::Method), an
    /// untextured light on a `FLOAT32_BLENDABLE` device), brute force otherwise, and its plan
    /// says so. After it writes new vertices, the engine calls
    /// [`vertices_changed`](Self::vertices_changed) before the next `prepare`, and records its
    /// writes before the pass's `record`.
    ///
    /// Errors: a buffer without `VERTEX` usage or too small for `vertex_count` vertices at
    /// `stride` from `position_offset`, a stride that is not a multiple of 4 of at least 12 (or
    /// over the device's `max_vertex_buffer_array_stride`), an offset that is not a multiple of
    /// 4, no vertices, an index count that is not a non-zero multiple of 3, an index ≥
    /// `vertex_count`, or bounds that are not finite with min ≤ max.
    pub fn insert_buffer_mesh(
        &mut self,
        device: &wgpu::Device,
        mesh: &VolumetricBufferMesh<'_>,
    ) -> Result<MeshId, Error> {
        check_buffer_mesh(device, mesh)?;
        let (id, s) = self.place(ShadowCaster::Buffer {
            bounds: mesh.bounds,
        });
        self.meshes.put_buffer_mesh(device, s, mesh);
        Ok(id)
    }

    /// Says that the engine wrote new vertices into mesh `id`'s buffer (one inserted with
    /// [`insert_buffer_mesh`](Self::insert_buffer_mesh)), optionally with new bounds: the next
    /// frame renders the shadow maps again, as after [`update_mesh`](Self::update_mesh).
    ///
    /// Errors: a removed or unknown id, a mesh the pass owns (use `update_mesh`), or bounds that
    /// are not finite with min ≤ max.
    pub fn vertices_changed(
        &mut self,
        id: MeshId,
        bounds: Option<(Vec3, Vec3)>,
    ) -> Result<(), Error> {
        self.slots.check("mesh", id.0, id.1)?;
        let ShadowCaster::Buffer { bounds: b } = &mut self.casters[id.0 as usize] else {
            return Err(invalid(
                "vertices_changed is for a mesh inserted with insert_buffer_mesh; the pass owns this one's vertices (use update_mesh)",
            ));
        };
        if let Some(new) = bounds {
            check_buffer_bounds(new)?;
            *b = new;
        }
        self.forget_geometry();
        Ok(())
    }

    /// Takes a slot for `caster`: its id and index.
    fn place(&mut self, caster: ShadowCaster) -> (MeshId, usize) {
        let (slot, generation) = self.slots.insert();
        let s = slot as usize;
        if s == self.casters.len() {
            self.casters.push(caster);
        } else {
            self.casters[s] = caster;
        }
        (MeshId(slot, generation), s)
    }

    /// Replaces mesh `id`'s geometry (an animated or streamed mesh), keeping its id: the edge
    /// adjacency is rebuilt, and the GPU buffers are rewritten in place when the vertex and
    /// index counts are unchanged (nothing is allocated), replaced otherwise. The next frame
    /// rebuilds the shadow map and the shadow volumes.
    ///
    /// Errors: an id that was removed or never inserted, or a mesh whose vertices are in the
    /// engine's buffer (use [`vertices_changed`](Self::vertices_changed)).
    pub fn update_mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        id: MeshId,
        mesh: &Mesh,
    ) -> Result<(), Error> {
        self.slots.check("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        if let ShadowCaster::Buffer { .. } = self.casters[s] {
            return Err(invalid(
                "this mesh's vertices are in the engine's buffer: write them there and call vertices_changed",
            ));
        }
        self.casters[s] = ShadowCaster::owned(mesh);
        if !self.meshes.rewrite_mesh(queue, s, mesh) {
            self.meshes.put_mesh(device, s, mesh);
        }
        self.forget_geometry();
        Ok(())
    }

    /// Removes mesh `id`: its GPU buffers are dropped and its slot freed; `id` is stale from
    /// now on (an error in a frame's occluders, `update_mesh` and `remove_mesh`).
    ///
    /// Errors: an id that was removed or never inserted.
    pub fn remove_mesh(&mut self, id: MeshId) -> Result<(), Error> {
        self.slots.remove("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        self.casters[s] = placeholder();
        self.meshes.free_mesh(s);
        Ok(())
    }

    /// Forgets the shadow map and the shadow volumes the cache says were made: their keys
    /// name meshes by id, and an updated mesh keeps its id. (A new or reused slot has a new
    /// id, so inserting and removing need not; the F′ table does not depend on meshes.)
    fn forget_geometry(&mut self) {
        for slot in &mut self.lights {
            slot.cache.shadow_map = None;
            slot.cache.volumes = None;
        }
    }

    /// How many meshes are inserted and not removed.
    pub fn mesh_count(&self) -> usize {
        self.slots.live_count()
    }

    /// How many GPU buffers the pass holds for meshes (two per live mesh): what a mesh churn
    /// must leave flat.
    pub fn mesh_buffer_count(&self) -> usize {
        2 * self.meshes.mesh_buffer_count()
    }
}

/// A buffer mesh's buffer, layout, counts, indices and bounds (see
/// [`VolumetricShadowPass::insert_buffer_mesh`]).
fn check_buffer_mesh(device: &wgpu::Device, mesh: &VolumetricBufferMesh<'_>) -> Result<(), Error> {
    let usage = mesh.vertices.usage();
    if !usage.contains(wgpu::BufferUsages::VERTEX) {
        return Err(invalid(format!(
            "a buffer mesh's vertex buffer needs VERTEX usage, has {usage:?}"
        )));
    }
    let max_stride = device.limits().max_vertex_buffer_array_stride;
    if mesh.stride < 12 || !mesh.stride.is_multiple_of(4) || mesh.stride > max_stride {
        return Err(invalid(format!(
            "the stride must be a multiple of 4 from 12 (three f32) to the device's {max_stride}, got {}",
            mesh.stride
        )));
    }
    if !mesh.position_offset.is_multiple_of(4) {
        return Err(invalid(format!(
            "the position offset must be a multiple of 4, got {}",
            mesh.position_offset
        )));
    }
    let needed = (mesh.vertex_count > 0).then(|| {
        u64::from(mesh.position_offset)
            + u64::from(mesh.vertex_count - 1) * u64::from(mesh.stride)
            + 12
    });
    match needed {
        Some(n) if n <= mesh.vertices.size() => {}
        _ => {
            return Err(invalid(format!(
                "{} vertices {} bytes apart from byte {} need {} bytes and at least one vertex; the buffer has {}",
                mesh.vertex_count,
                mesh.stride,
                mesh.position_offset,
                needed.unwrap_or(0),
                mesh.vertices.size()
            )));
        }
    }
    check_buffer_indices(mesh.indices, mesh.vertex_count)?;
    check_buffer_bounds(mesh.bounds)
}
