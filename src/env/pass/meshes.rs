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
use crate::env::{EnvMesh, EnvMeshId};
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
        let (slot, generation) = self.slots.insert();
        let gpu = self.upload(device, mesh);
        let facts = self.facts(mesh, atlas);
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

    /// Removes mesh `id`: its GPU buffers are dropped and its slot freed; `id` is stale from
    /// now on (an error in a frame's instances, `update_mesh` and `remove_mesh`).
    ///
    /// Errors: an id that was removed or never inserted.
    pub fn remove_mesh(&mut self, device: &wgpu::Device, id: EnvMeshId) -> Result<(), Error> {
        self.slots.remove("mesh", id.0, id.1)?;
        let s = id.0 as usize;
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
