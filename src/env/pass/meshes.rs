//! The meshes an engine inserts, updates and removes in an [`EnvShadowPass`]: slot ids with
//! generations (`gpu::slots`), GPU buffers rewritten in place when the sizes match, and what the
//! plan knows of each mesh (bounds, convexity, vertex count, atlas). The convexity test,
//! O(vertices × triangles), is not run here: [`EnvMesh::new`] runs it once per mesh value and
//! the pass copies its answer; a transform never runs it, since an
//! [`EnvInstance`](crate::env::EnvInstance)'s transform is read every frame.

use super::{EnvShadowPass, invalid};
use crate::Error;
use crate::env::plan::MeshFacts;
use crate::env::stages::GpuMesh;
use crate::env::{EnvBufferMesh, EnvMesh, EnvMeshId, EnvVertex};
use crate::scene::{check_buffer_bounds, check_buffer_indices};
use wgpu::util::DeviceExt;

/// What a removed mesh's slot holds until it is reused: nothing to draw.
const REMOVED: MeshFacts = MeshFacts {
    bounds: (glam::Vec3::ZERO, glam::Vec3::ZERO),
    convex: true,
    vertex_count: 0,
    atlas: 0,
};

impl EnvShadowPass {
    /// Uploads a mesh (vertex buffer, index buffer, and the storage view the visibility pass
    /// reads). A slot freed by [`remove_mesh`](Self::remove_mesh) is reused, under a new id.
    pub fn insert_mesh(&mut self, device: &wgpu::Device, mesh: &EnvMesh) -> EnvMeshId {
        self.insert(device, mesh, 0)
    }

    /// Uploads a receiver whose visibility is computed **per texel** of a `size`² UV atlas (the
    /// paper's alternative to per-vertex visibility) instead of per vertex: its UVs must lie in
    /// \[0, 1\]² and must not overlap (each surface point its own texel). Shading looks the
    /// coefficients up bilinearly at the pixel's UV, so shadows no longer need dense vertices.
    ///
    /// Errors: `size` outside 4..=4096 or the device's texture limit, or a UV outside \[0, 1\].
    pub fn insert_mesh_with_atlas(
        &mut self,
        device: &wgpu::Device,
        mesh: &EnvMesh,
        size: u32,
    ) -> Result<EnvMeshId, Error> {
        if !(4..=4096).contains(&size) || size > device.limits().max_texture_dimension_2d {
            return Err(invalid(
                "size",
                format!("the atlas side must be in 4..=4096, got {size}"),
            ));
        }
        check_atlas_uvs(mesh)?;
        Ok(self.insert(device, mesh, size))
    }

    fn insert(&mut self, device: &wgpu::Device, mesh: &EnvMesh, atlas: u32) -> EnvMeshId {
        let gpu = self.upload(device, mesh);
        let facts = self.facts(mesh, atlas);
        self.place(gpu, facts, false)
    }

    /// Puts an uploaded mesh in a new slot (a freed one, or one more), and notes whether its
    /// vertices are the engine's ([`insert_buffer_mesh`](Self::insert_buffer_mesh)).
    fn place(&mut self, gpu: GpuMesh, facts: MeshFacts, engine_owned: bool) -> EnvMeshId {
        let (slot, generation) = self.slots.insert();
        let s = slot as usize;
        if s == self.meshes.len() {
            self.meshes.push(gpu);
            self.mesh_facts.push(facts);
        } else {
            self.meshes[s] = gpu;
            self.mesh_facts[s] = facts;
            // The plan's keys name meshes by slot: a reused slot must not match the old mesh.
            self.forget_geometry();
        }
        if engine_owned {
            self.buffer_meshes.insert(s);
        } else {
            self.buffer_meshes.remove(&s);
        }
        EnvMeshId(slot, generation)
    }

    /// Replaces mesh `id`'s geometry (an animated, skinned-on-the-CPU or streamed mesh),
    /// keeping its id and its atlas: the buffers are rewritten in place when the vertex and
    /// index counts are unchanged (nothing is allocated), replaced otherwise; the convexity is
    /// tested again. The next frame redraws the shadow maps and recomputes the visibility.
    ///
    /// Errors: an id that was removed or never inserted, or (an atlas mesh) a UV outside
    /// \[0, 1\].
    pub fn update_mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        id: EnvMeshId,
        mesh: &EnvMesh,
    ) -> Result<(), Error> {
        self.slots.check("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        if self.buffer_meshes.contains(&s) {
            return Err(invalid(
                "mesh",
                "this mesh's vertices are in the engine's buffer: write them there and call vertices_changed",
            ));
        }
        let atlas = self.mesh_facts[s].atlas;
        if atlas > 0 {
            check_atlas_uvs(mesh)?;
        }
        let old = &self.meshes[s];
        let (vertex_bytes, index_bytes): (&[u8], &[u8]) = (
            bytemuck::cast_slice(mesh.vertices()),
            bytemuck::cast_slice(mesh.indices()),
        );
        if old.vertices.size() == vertex_bytes.len() as u64
            && old.indices.size() == index_bytes.len() as u64
        {
            queue.write_buffer(&old.vertices, 0, vertex_bytes);
            queue.write_buffer(&old.indices, 0, index_bytes);
        } else {
            self.meshes[s] = self.upload(device, mesh);
        }
        self.mesh_facts[s] = self.facts(mesh, atlas);
        self.forget_geometry();
        Ok(())
    }

    /// Inserts a mesh whose vertices live in a buffer **the engine owns and writes** (skinning
    /// on the engine's side, e.g. a compute shader that poses the mesh every frame): the shadow
    /// maps draw from it and the visibility pass reads it, in the layout of [`EnvVertex`]
    /// (32 bytes: position, normal, UV, model space), so nothing is copied. The pass keeps a
    /// handle to the buffer (not a copy) and its own index buffer. Visibility is per vertex
    /// (no atlas).
    ///
    /// The pass cannot see the vertices, so the engine states what the plan needs:
    /// [`EnvBufferMesh::bounds`], a model-space box that holds **every pose** (the shadow maps
    /// are fitted to it), and [`EnvBufferMesh::convex`] (`false` is always safe). After it
    /// writes new vertices, the engine calls [`vertices_changed`](Self::vertices_changed) before
    /// the next `prepare`, and records its writes before the pass's `record` (the same encoder
    /// or an earlier submission). Vertices the pass reads with no `vertices_changed` since they
    /// were written leave the kept shadow maps and visibility stale.
    ///
    /// Errors: a buffer without `VERTEX` and `STORAGE` usage or smaller than
    /// `vertex_count`·32 bytes, no vertices, an index count that is not a non-zero multiple of
    /// 3, an index ≥ `vertex_count`, or bounds that are not finite with min ≤ max.
    pub fn insert_buffer_mesh(
        &mut self,
        device: &wgpu::Device,
        mesh: &EnvBufferMesh<'_>,
    ) -> Result<EnvMeshId, Error> {
        check_buffer_mesh(mesh)?;
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("env buffer-mesh indices"),
            contents: bytemuck::cast_slice(mesh.indices),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
        });
        let gpu = GpuMesh {
            vertices: mesh.vertices.clone(),
            group: self.visibility.mesh_group(device, mesh.vertices),
            indices,
            index_count: mesh.indices.len() as u32,
        };
        let facts = MeshFacts {
            bounds: mesh.bounds,
            convex: mesh.convex,
            vertex_count: mesh.vertex_count,
            atlas: 0,
        };
        Ok(self.place(gpu, facts, true))
    }

    /// Says that the engine wrote new vertices into mesh `id`'s buffer (one inserted with
    /// [`insert_buffer_mesh`](Self::insert_buffer_mesh)), optionally with new bounds: the next
    /// frame redraws the shadow maps and recomputes the visibility, as after
    /// [`update_mesh`](Self::update_mesh).
    ///
    /// Errors: a removed or unknown id, a mesh the pass owns (use `update_mesh`), or bounds that
    /// are not finite with min ≤ max.
    pub fn vertices_changed(
        &mut self,
        id: EnvMeshId,
        bounds: Option<(glam::Vec3, glam::Vec3)>,
    ) -> Result<(), Error> {
        self.slots.check("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        if !self.buffer_meshes.contains(&s) {
            return Err(invalid(
                "mesh",
                "vertices_changed is for a mesh inserted with insert_buffer_mesh; the pass owns this one's vertices (use update_mesh)",
            ));
        }
        if let Some(b) = bounds {
            check_buffer_bounds(b)?;
            self.mesh_facts[s].bounds = b;
        }
        self.forget_geometry();
        Ok(())
    }

    /// Removes mesh `id`: its GPU buffers are dropped and its slot freed; `id` is stale from
    /// now on (an error in a frame's instances, `update_mesh` and `remove_mesh`).
    ///
    /// Errors: an id that was removed or never inserted.
    pub fn remove_mesh(&mut self, device: &wgpu::Device, id: EnvMeshId) -> Result<(), Error> {
        self.slots.remove("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        self.buffer_meshes.remove(&s);
        let placeholder = self.placeholder(device);
        self.meshes[s] = placeholder;
        self.mesh_facts[s] = REMOVED;
        Ok(())
    }

    /// How many meshes are inserted and not removed.
    pub fn mesh_count(&self) -> usize {
        self.slots.live_count()
    }

    /// How many distinct GPU buffers the pass holds for meshes (two per live mesh, and the two
    /// of the one placeholder that removed slots share): what a mesh churn must leave flat.
    pub fn mesh_buffer_count(&self) -> usize {
        2 * self.slots.live_count() + if self.removed_mesh.is_some() { 2 } else { 0 }
    }

    /// The buffers and visibility bind group of `mesh`.
    fn upload(&self, device: &wgpu::Device, mesh: &EnvMesh) -> GpuMesh {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("env mesh vertices"),
            contents: bytemuck::cast_slice(mesh.vertices()),
            usage: wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("env mesh indices"),
            contents: bytemuck::cast_slice(mesh.indices()),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
        });
        let group = self.visibility.mesh_group(device, &vertices);
        GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices().len() as u32,
            group,
        }
    }

    /// What the plan knows of `mesh` (its convexity as [`EnvMesh::new`] found it).
    fn facts(&self, mesh: &EnvMesh, atlas: u32) -> MeshFacts {
        MeshFacts {
            bounds: mesh.bounds(),
            convex: mesh.is_convex(),
            vertex_count: mesh.vertices().len() as u32,
            atlas,
        }
    }

    /// The placeholder a removed slot holds (made once; its handles are shared).
    fn placeholder(&mut self, device: &wgpu::Device) -> GpuMesh {
        if self.removed_mesh.is_none() {
            let empty = EnvMesh::placeholder();
            self.removed_mesh = Some(self.upload(device, &empty));
        }
        let p = self.removed_mesh.as_ref().expect("made above");
        GpuMesh {
            vertices: p.vertices.clone(),
            indices: p.indices.clone(),
            index_count: 0,
            group: p.group.clone(),
        }
    }

    /// Forgets what the shadow maps, the static maps and the visibility were made from: their
    /// keys name meshes by slot and transform, not by geometry.
    fn forget_geometry(&mut self) {
        self.cache.shadow_key = None;
        self.cache.static_maps = None;
        self.cache.last_casters = None;
        self.cache.visibility_key = None;
    }
}

/// An atlas mesh's UVs must lie in \[0, 1\]².
fn check_atlas_uvs(mesh: &EnvMesh) -> Result<(), Error> {
    if let Some(v) = mesh
        .vertices()
        .iter()
        .find(|v| !v.uv.iter().all(|c| (0.0..=1.0).contains(c)))
    {
        return Err(invalid(
            "mesh",
            format!("atlas UVs must lie in [0, 1]², got {:?}", v.uv),
        ));
    }
    Ok(())
}

/// A buffer mesh's buffer, counts, indices and bounds (see
/// [`EnvShadowPass::insert_buffer_mesh`]).
fn check_buffer_mesh(mesh: &EnvBufferMesh<'_>) -> Result<(), Error> {
    let usage = mesh.vertices.usage();
    let needed = wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE;
    if !usage.contains(needed) {
        return Err(invalid(
            "mesh",
            format!("a buffer mesh's vertex buffer needs VERTEX and STORAGE usage, has {usage:?}"),
        ));
    }
    let stride = std::mem::size_of::<EnvVertex>() as u64;
    if mesh.vertex_count == 0 || mesh.vertices.size() < u64::from(mesh.vertex_count) * stride {
        return Err(invalid(
            "mesh",
            format!(
                "{} vertices need {} bytes (EnvVertex, {stride} bytes each) and at least one; the buffer has {}",
                mesh.vertex_count,
                u64::from(mesh.vertex_count) * stride,
                mesh.vertices.size()
            ),
        ));
    }
    check_buffer_indices(mesh.indices, mesh.vertex_count)?;
    check_buffer_bounds(mesh.bounds)
}
