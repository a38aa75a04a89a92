//! Bond frames without the repeated pairs (schema v2, see `BondFrame` in
//! `schemas/slope/v1/frame.proto`).
//!
//! The bond set of a run only shrinks between bond creations: bonds break
//! (each break is an event at its exact step) and never re-form. So the
//! writer sends the pairs `i`, `j` once, in a *key* frame, and every later
//! frame carries a bitmap `intact` over the key frame's bonds plus the values
//! of the intact ones, in the key frame's order. A frame whose bonds are not
//! an ordered subset of the key frame's (new bonds) becomes the next key frame.
//!
//! [`BondKeys::encode`] is the writer's side, [`expand`] the reader's.

use super::pb;

/// A bond frame whose pairs do not follow from its key frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BondSetError {
    /// The frame refers to a key frame the log does not hold.
    #[error(
        "bond frame at step {step} refers to a key frame at step {key_step} that is not in the log"
    )]
    MissingKey {
        /// Step of the frame.
        step: u64,
        /// Step of the key frame it refers to.
        key_step: u64,
    },
    /// The bitmap does not fit the key frame or the values.
    #[error("bond frame at step {step}: intact bitmap of {bytes} bytes with {set} bits set does not fit {keys} key-frame bonds and {values} values")]
    Bitmap {
        /// Step of the frame.
        step: u64,
        /// Bytes in the bitmap.
        bytes: usize,
        /// Bits set.
        set: usize,
        /// Bonds in the key frame.
        keys: usize,
        /// Values per float field in the frame.
        values: usize,
    },
}

/// The writer's last key frame: its step, time and pairs.
#[derive(Debug, Clone, Default)]
pub struct BondKeys {
    key: Option<(u64, f64, Vec<u32>, Vec<u32>)>,
}

impl BondKeys {
    /// The frame as written: `f` itself marked as a key frame when its bonds
    /// are not an ordered subset of the last key frame's (or there is none),
    /// else without pairs and with the `intact` bitmap.
    pub fn encode(&mut self, f: &pb::BondFrame) -> pb::BondFrame {
        if let Some((step, time, ki, kj)) = &self.key {
            if let Some(intact) = subset_bitmap(ki, kj, &f.i, &f.j) {
                return pb::BondFrame {
                    step: f.step,
                    time: f.time,
                    force_n: f.force_n.clone(),
                    force_t: f.force_t.clone(),
                    moment: f.moment.clone(),
                    tensile_ratio: f.tensile_ratio.clone(),
                    shear_ratio: f.shear_ratio.clone(),
                    intact,
                    bond_set_step: *step,
                    bond_set_time: *time,
                    ..Default::default()
                };
            }
        }
        self.key = Some((f.step, f.time, f.i.clone(), f.j.clone()));
        pb::BondFrame {
            intact: Vec::new(),
            bond_set_step: f.step,
            bond_set_time: f.time,
            ..f.clone()
        }
    }
}

/// The bitmap of `(i, j)` within the key pairs `(ki, kj)`, if every pair is
/// there in the same order; empty when all key pairs are present.
fn subset_bitmap(ki: &[u32], kj: &[u32], i: &[u32], j: &[u32]) -> Option<Vec<u8>> {
    if i.len() != j.len() || i.len() > ki.len() {
        return None;
    }
    if i == ki && j == kj {
        return Some(Vec::new());
    }
    let mut bits = vec![0u8; ki.len().div_ceil(8)];
    let mut k = 0;
    for (a, b) in i.iter().zip(j) {
        while k < ki.len() && (ki[k], kj[k]) != (*a, *b) {
            k += 1;
        }
        if k == ki.len() {
            return None;
        }
        bits[k / 8] |= 1 << (k % 8);
        k += 1;
    }
    Some(bits)
}

/// Whether `f` is a frame without pairs that refers to a key frame.
pub fn needs_key(f: &pb::BondFrame) -> bool {
    f.i.is_empty() && (!f.force_n.is_empty() || !f.intact.is_empty())
}

/// Whether `f` is a key frame (its pairs define the bond set of later frames).
pub fn is_key(f: &pb::BondFrame) -> bool {
    !f.i.is_empty() && f.bond_set_step == f.step && f.bond_set_time == f.time
}

/// Fills in the pairs of a frame that [`needs_key`] from its key frame's
/// pairs `(ki, kj)`, and clears the bond-set fields of every frame, so the
/// frame reads as the simulation made it.
pub fn expand(f: &mut pb::BondFrame, ki: &[u32], kj: &[u32]) -> Result<(), BondSetError> {
    if needs_key(f) {
        let values = f.force_n.len();
        let bad = |set| BondSetError::Bitmap {
            step: f.step,
            bytes: f.intact.len(),
            set,
            keys: ki.len(),
            values,
        };
        if f.intact.is_empty() {
            if values != ki.len() {
                return Err(bad(ki.len()));
            }
            f.i = ki.to_vec();
            f.j = kj.to_vec();
        } else {
            let set: usize = f.intact.iter().map(|b| b.count_ones() as usize).sum();
            let fits = f.intact.len() == ki.len().div_ceil(8)
                && (ki.len().is_multiple_of(8)
                    || f.intact[f.intact.len() - 1] >> (ki.len() % 8) == 0);
            if !fits || set != values {
                return Err(bad(set));
            }
            for k in 0..ki.len() {
                if f.intact[k / 8] >> (k % 8) & 1 == 1 {
                    f.i.push(ki[k]);
                    f.j.push(kj[k]);
                }
            }
        }
    }
    clear_set_fields(f);
    Ok(())
}

/// Clears the bond-set fields (`intact`, `bond_set_step`, `bond_set_time`).
pub fn clear_set_fields(f: &mut pb::BondFrame) {
    f.intact.clear();
    f.bond_set_step = 0;
    f.bond_set_time = 0.0;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(step: u64, pairs: &[(u32, u32)]) -> pb::BondFrame {
        pb::BondFrame {
            step,
            time: step as f64 * 1e-3,
            i: pairs.iter().map(|p| p.0).collect(),
            j: pairs.iter().map(|p| p.1).collect(),
            force_n: pairs.iter().map(|p| p.0 as f32 + 0.5).collect(),
            force_t: vec![1.0; pairs.len()],
            moment: vec![2.0; pairs.len()],
            ..Default::default()
        }
    }

    #[test]
    fn key_frames_only_when_the_set_grows_and_frames_expand_back() {
        let all: Vec<(u32, u32)> = (0..11).map(|k| (k, k + 1)).collect();
        let mut w = BondKeys::default();
        let f0 = frame(0, &all);
        let e0 = w.encode(&f0);
        assert!(is_key(&e0) && e0.i == f0.i && e0.intact.is_empty());
        // Unchanged: no pairs, no bitmap.
        let f1 = frame(5, &all);
        let e1 = w.encode(&f1);
        assert!(needs_key(&e1) && e1.intact.is_empty() && e1.bond_set_step == 0);
        // Two broken (bits 3 and 9 cleared).
        let some: Vec<_> = all
            .iter()
            .copied()
            .filter(|p| p.0 != 3 && p.0 != 9)
            .collect();
        let f2 = frame(10, &some);
        let e2 = w.encode(&f2);
        assert_eq!(e2.intact, vec![0b1111_0111, 0b0000_0101]);
        // A new bond: a new key frame.
        let mut more = some.clone();
        more.push((20, 21));
        let f3 = frame(15, &more);
        let e3 = w.encode(&f3);
        assert!(is_key(&e3) && e3.i == f3.i);
        let mut e4 = w.encode(&frame(20, &[]));
        assert_eq!(e4.intact, vec![0, 0]);
        for (mut e, f, key) in [
            (e0, f0, &all),
            (e1, f1, &all),
            (e2, f2, &all),
            (e3, f3, &more),
        ] {
            let (ki, kj): (Vec<u32>, Vec<u32>) = key.iter().copied().unzip();
            expand(&mut e, &ki, &kj).unwrap();
            assert_eq!(e, f);
        }
        let (ki, kj): (Vec<u32>, Vec<u32>) = more.iter().copied().unzip();
        expand(&mut e4, &ki, &kj).unwrap();
        assert_eq!(e4, frame(20, &[]));
        // A bitmap that does not fit is refused.
        let mut bad = w.encode(&frame(25, &more[..3]));
        bad.intact.push(0);
        assert!(matches!(
            expand(&mut bad, &ki, &kj),
            Err(BondSetError::Bitmap { .. })
        ));
    }
}
