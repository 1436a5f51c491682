//! The meshes an engine inserts, updates and removes in a [`VolumetricShadowPass`]: slot ids
//! with generations (`gpu::slots`), the edge adjacency built once per upload, the GPU buffers
//! rewritten in place when the sizes match, and, on an update, the plan's cached shadow map and
//! shadow volumes forgotten (they were made from the old geometry under the same id). Per-frame motion needs
//! none of this: an [`Occluder`](crate::volumetric::Occluder)'s transform is read every frame.

use super::VolumetricShadowPass;
use crate::Error;
use crate::scene::Mesh;
use crate::volumetric::MeshId;
use crate::volumetric::plan::ShadowCaster;
use crate::volumetric::volumes::EdgeAdjacency;
use glam::Vec3;

/// What a removed mesh's slot holds until it is reused: one degenerate triangle.
fn placeholder() -> ShadowCaster {
    let mesh = Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1, 2]).expect("one triangle is a mesh");
    ShadowCaster {
        adjacency: EdgeAdjacency::new(&mesh),
        mesh,
    }
}

impl VolumetricShadowPass {
    /// Uploads a shadow-casting mesh and builds its edge adjacency (once per upload). A slot
    /// freed by [`remove_mesh`](Self::remove_mesh) is reused, under a new id.
    pub fn insert_mesh(&mut self, device: &wgpu::Device, mesh: &Mesh) -> MeshId {
        let (slot, generation) = self.slots.insert();
        let caster = ShadowCaster {
            adjacency: EdgeAdjacency::new(mesh),
            mesh: mesh.clone(),
        };
        let s = slot as usize;
        if s == self.casters.len() {
            self.casters.push(caster);
        } else {
            self.casters[s] = caster;
        }
        self.meshes.put_mesh(device, s, mesh);
        MeshId(slot, generation)
    }

    /// Replaces mesh `id`'s geometry (an animated or streamed mesh), keeping its id: the edge
    /// adjacency is rebuilt, and the GPU buffers are rewritten in place when the vertex and
    /// index counts are unchanged (nothing is allocated), replaced otherwise. The next frame
    /// rebuilds the shadow map and the shadow volumes.
    ///
    /// Errors: an id that was removed or never inserted.
    pub fn update_mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        id: MeshId,
        mesh: &Mesh,
    ) -> Result<(), Error> {
        self.slots.check("mesh", id.0, id.1)?;
        let s = id.0 as usize;
        self.casters[s] = ShadowCaster {
            adjacency: EdgeAdjacency::new(mesh),
            mesh: mesh.clone(),
        };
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
