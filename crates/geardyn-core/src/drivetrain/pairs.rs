//! Tooth-pair meshes in the assembly (crate::mesh::pairs; docs/model.md §4c): the mesh force
//! as the sum over the pairs whose flanks touch, one guard per pair and flank, and the pairs'
//! contact bits through segment changes.
//!
//! A mesh's mode carries [`PairBits`]: which of its two slots hold a pair in the path of
//! contact in the current segment, and which of those touch on the drive or the back flank.
//! The mesh's [`Contact`] is derived from them (drive if a drive flank touches, …), so the rest
//! of the assembly (separated meshes apply no force; the output's contact code) is unchanged.
//! Pair j's guard is its gap g = δ − b0 − e_j (drive) or −δ − b0 − e'_j (back), positive while
//! it touches; its sign flips the bit. With zero separations every pair's guard is the
//! combined mesh's δ ∓ b0 bit for bit, and the pairs change together.

use super::assembly::{Assembly, MeshElement, MeshMode};
use crate::mesh::{Contact, Segment, ToothPairs};

/// The contact bits of a tooth-pair mesh: bit s for slot s (0: the pair that entered at the
/// start of the current mesh cycle, 1: the one before).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PairBits {
    in_path: u8,
    drive: u8,
    back: u8,
}

#[inline(always)]
fn has(mask: u8, slot: usize) -> bool {
    (mask >> slot) & 1 == 1
}

impl PairBits {
    /// The mesh's contact: drive if a drive flank touches, back if a back flank does.
    pub(super) fn contact(&self) -> Contact {
        if self.drive != 0 {
            Contact::Drive
        } else if self.back != 0 {
            Contact::Back
        } else {
            Contact::Separated
        }
    }

    /// The slots in the path, in order.
    fn slots(&self) -> impl Iterator<Item = usize> + '_ {
        (0..2).filter(|&s| has(self.in_path, s))
    }

    /// Number of guards: two (drive, back) per pair in the path.
    pub(super) fn guards(&self) -> usize {
        2 * self.in_path.count_ones() as usize
    }

    /// (slot, back flank) of this mesh's guard number `i` (< [`Self::guards`]).
    pub(super) fn guard(&self, i: usize) -> (usize, bool) {
        let slot = self
            .slots()
            .nth(i / 2)
            .expect("guard of a pair in the path");
        (slot, i % 2 == 1)
    }

    fn touches(&self, slot: usize, back: bool) -> bool {
        has(if back { self.back } else { self.drive }, slot)
    }

    fn flip(&mut self, slot: usize, back: bool) {
        let mask = if back {
            &mut self.back
        } else {
            &mut self.drive
        };
        *mask ^= 1 << slot;
    }
}

/// The tooth pairs of a tooth-pair mesh.
#[inline(always)]
fn pairs_of(m: &MeshElement) -> &ToothPairs {
    m.pairs.as_deref().expect("a tooth-pair mesh")
}

impl Assembly {
    /// The gaps [drive, back] [m] of slot `slot`'s pair at mesh position `u`, deflection `dte`:
    /// δ − b0 − e and −δ − b0 − e', positive while its flanks touch.
    #[inline(always)]
    fn pair_gaps(
        m: &MeshElement,
        segment: &Segment,
        slot: usize,
        u: f64,
        dte: f64,
        b0: f64,
    ) -> [f64; 2] {
        let p = pairs_of(m);
        let [ed, eb] = p.separation(p.pair_index(slot, segment), u);
        [dte - b0 - ed, -dte - b0 - eb]
    }

    /// The mode of tooth-pair mesh `m` in `segment` at (t, y): a pair that was in the path of
    /// `old` keeps its bits, a pair new to the path touches where its gap is positive.
    pub(super) fn pair_mode(
        &self,
        m: &MeshElement,
        old: Option<&MeshMode>,
        segment: Segment,
        t: f64,
        y: &[f64],
    ) -> MeshMode {
        let p = pairs_of(m);
        let (dte, u) = (self.deflection_at(m, t, y), self.mesh_position(m, t, y));
        let b = self.clearance(m, t)[0];
        let mut bits = PairBits::default();
        for slot in (0..2).filter(|&s| p.in_path(s, &segment)) {
            bits.in_path |= 1 << slot;
            let n = p.pair_index(slot, &segment);
            let kept = old.and_then(|o| {
                o.pairs
                    .slots()
                    .find(|&k| p.pair_index(k, &o.segment) == n)
                    .map(|k| [false, true].map(|back| o.pairs.touches(k, back)))
            });
            let touch = kept
                .unwrap_or_else(|| Self::pair_gaps(m, &segment, slot, u, dte, b).map(|g| g > 0.0));
            for (back, on) in [false, true].into_iter().zip(touch) {
                if on {
                    bits.flip(slot, back);
                }
            }
        }
        let mut mode = m.mode(bits.contact(), segment);
        mode.pairs = bits;
        mode
    }

    /// The mode of mesh `m` after its segment changes to `segment` at (t, y).
    pub(super) fn mode_in_segment(
        &self,
        m: &MeshElement,
        old: &MeshMode,
        segment: Segment,
        t: f64,
        y: &[f64],
    ) -> MeshMode {
        if m.pairs.is_some() {
            self.pair_mode(m, Some(old), segment, t, y)
        } else {
            m.mode(old.contact, segment)
        }
    }

    /// Mesh force F [N] of tooth-pair mesh `m` in `mode` (Σ over touching pairs of
    /// k_j·(δ ∓ b0 ∓ e_j), plus c_m(Σ k_j)·δ̇) and the stiffness of the pairs in the path [N/m].
    #[inline(never)]
    pub(super) fn pair_force(
        &self,
        m: &MeshElement,
        t: f64,
        y: &[f64],
        rates: &[f64],
        mode: &MeshMode,
    ) -> (f64, f64) {
        let p = pairs_of(m);
        let (dte, rate) = self.deflection::<true>(m, t, y, rates);
        let u = self.mesh_position(m, t, y);
        let [b0, b_rate] = self.clearance(m, t);
        let (mut force, mut touching, mut path, mut back_touching) = (0.0, 0.0, 0.0, false);
        for slot in mode.pairs.slots() {
            let k = p.stiffness_in(slot, u, &mode.segment);
            path += k;
            let (drive, back) = (
                mode.pairs.touches(slot, false),
                mode.pairs.touches(slot, true),
            );
            if !(drive || back) {
                continue;
            }
            let [ed, eb] = p.separation(p.pair_index(slot, &mode.segment), u);
            force += if drive {
                k * (dte - b0 - ed)
            } else {
                k * (dte + b0 + eb)
            };
            touching += k;
            back_touching |= back;
        }
        if touching > 0.0 {
            // The flanks' approach rate δ̇ ∓ ḃ (ḃ = 0 unless the runout moves the centres).
            let approach = if back_touching {
                rate + b_rate
            } else {
                rate - b_rate
            };
            force += m.law.damping(touching) * approach;
        }
        (force, path)
    }

    /// Writes the guards of tooth-pair mesh `m` in `mode` into `out` from `n`; returns the new
    /// count.
    pub(super) fn write_pair_guards(
        &self,
        m: &MeshElement,
        mode: &MeshMode,
        t: f64,
        y: &[f64],
        out: &mut [f64],
        mut n: usize,
    ) -> usize {
        let (dte, u) = (self.deflection_at(m, t, y), self.mesh_position(m, t, y));
        let b = self.clearance(m, t)[0];
        for slot in mode.pairs.slots() {
            let gaps = Self::pair_gaps(m, &mode.segment, slot, u, dte, b);
            for (back, g) in [false, true].into_iter().zip(gaps) {
                out[n] = if mode.pairs.touches(slot, back) {
                    g
                } else {
                    -g
                };
                n += 1;
            }
        }
        n
    }

    /// The mode after pair `slot`'s `back` (or drive) flank guard of mesh `m` crossed zero at
    /// (t, y): its bit flips, and so does the other pair's on the same flank when its gap is the
    /// same number (zero separations: the pairs act as one spring).
    pub(super) fn pair_mode_after_guard(
        &self,
        m: &MeshElement,
        mode: &MeshMode,
        slot: usize,
        back: bool,
        t: f64,
        y: &[f64],
    ) -> MeshMode {
        let (dte, u) = (self.deflection_at(m, t, y), self.mesh_position(m, t, y));
        let (flank, b) = (back as usize, self.clearance(m, t)[0]);
        let g = Self::pair_gaps(m, &mode.segment, slot, u, dte, b)[flank];
        let mut next = *mode;
        next.pairs.flip(slot, back);
        for other in mode.pairs.slots().filter(|&s| s != slot) {
            let same = Self::pair_gaps(m, &mode.segment, other, u, dte, b)[flank];
            if same.to_bits() == g.to_bits()
                && mode.pairs.touches(other, back) == mode.pairs.touches(slot, back)
            {
                next.pairs.flip(other, back);
            }
        }
        next.contact = next.pairs.contact();
        next
    }

    /// Elastic energy ½·Σ k_j·g_j² [J] of the touching pairs of tooth-pair mesh `m`.
    pub(super) fn pair_energy(&self, m: &MeshElement, mode: &MeshMode, t: f64, y: &[f64]) -> f64 {
        let p = pairs_of(m);
        let (dte, u) = (self.deflection_at(m, t, y), self.mesh_position(m, t, y));
        let b = self.clearance(m, t)[0];
        mode.pairs
            .slots()
            .map(|slot| {
                let k = p.stiffness_in(slot, u, &mode.segment);
                let gaps = Self::pair_gaps(m, &mode.segment, slot, u, dte, b);
                gaps.iter()
                    .map(|g| 0.5 * k * g.max(0.0).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }
}
