//! The ids of what a pass uploads and the caller may update or remove (meshes): a slot
//! index, reused once freed, and a generation that a removal bumps, so an id kept after its
//! mesh was removed is told apart from the mesh that reuses its slot. Pure bookkeeping: the
//! passes keep their per-slot data in plain vectors indexed by the slot.

use crate::Error;

/// Live and free slots with their generations.
#[derive(Clone, Debug, Default)]
pub(crate) struct Slots {
    /// The current generation of each slot (bumped when its occupant is removed).
    generations: Vec<u32>,
    /// Whether each slot holds something.
    live: Vec<bool>,
    /// Freed slots, reused last-freed first.
    free: Vec<u32>,
}

impl Slots {
    /// Takes a slot: a freed one if there is one, else a new one at the end (then
    /// `slot == len() - 1`). Returns (slot, generation).
    pub fn insert(&mut self) -> (u32, u32) {
        if let Some(slot) = self.free.pop() {
            self.live[slot as usize] = true;
            return (slot, self.generations[slot as usize]);
        }
        self.generations.push(0);
        self.live.push(true);
        (self.generations.len() as u32 - 1, 0)
    }

    /// Checks that (`slot`, `generation`) names something live; `what` names the id in the
    /// error (`"mesh"`, `"occluders"`).
    pub fn check(&self, what: &'static str, slot: u32, generation: u32) -> Result<(), Error> {
        let s = slot as usize;
        if s >= self.live.len() {
            return Err(Error::InvalidArgument {
                name: what,
                reason: format!("mesh {slot} was not inserted into this pass"),
            });
        }
        if !self.live[s] || self.generations[s] != generation {
            return Err(Error::InvalidArgument {
                name: what,
                reason: format!("mesh {slot} (generation {generation}) was removed"),
            });
        }
        Ok(())
    }

    /// Frees a live slot: its id goes stale.
    pub fn remove(&mut self, what: &'static str, slot: u32, generation: u32) -> Result<(), Error> {
        self.check(what, slot, generation)?;
        let s = slot as usize;
        self.live[s] = false;
        self.generations[s] = self.generations[s].wrapping_add(1);
        self.free.push(slot);
        Ok(())
    }

    /// The number of live slots.
    pub fn live_count(&self) -> usize {
        self.live.iter().filter(|l| **l).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removed_ids_go_stale_and_slots_are_reused() {
        let mut s = Slots::default();
        let a = s.insert();
        let b = s.insert();
        assert_eq!((a, b), ((0, 0), (1, 0)));
        s.remove("mesh", a.0, a.1).unwrap();
        assert!(s.check("mesh", a.0, a.1).is_err());
        assert!(s.remove("mesh", a.0, a.1).is_err());
        let c = s.insert();
        assert_eq!(c, (0, 1));
        assert!(s.check("mesh", a.0, a.1).is_err());
        s.check("mesh", c.0, c.1).unwrap();
        assert!(s.check("mesh", 7, 0).is_err());
        assert_eq!(s.live_count(), 2);
    }
}
