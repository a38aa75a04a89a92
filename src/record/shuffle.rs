//! Byte-plane shuffling of a frame's f32 fields, the compact float encoding
//! of a log (`slope-sim record --compact`; the default is plain repeated
//! floats): all the first bytes of the floats, then all the second bytes,
//! and so on. Lossless; it puts the sign and exponent bytes (nearly constant
//! across particles) next to each other, which zstd then compresses well
//! (docs/log-format.md has the sizes of both encodings).
//!
//! In a message, the block is the `shuffled_f32` field and the repeated
//! float fields it replaces are empty; `shuffled_fields` lists their field
//! numbers in block order (schema v2; schema v1 logs have a fixed layout per
//! message, see [`fields`]). `Record::decode` unshuffles, so every Rust
//! reader sees plain fields. In Python (numpy):
//! `np.frombuffer(b, "u1").reshape(4, -1).T.copy().view("<f4").reshape(len(shuffled_fields), -1)`.

use super::pb;

/// A shuffled block that does not fit its message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShuffleError {
    /// The block length is not a whole number of floats per field.
    #[error("shuffled_f32 of {len} bytes does not hold {fields} fields of {n} floats")]
    Length {
        /// Bytes in the block.
        len: usize,
        /// Fields expected.
        fields: usize,
        /// Floats per field.
        n: usize,
    },
    /// `shuffled_fields` names a field that is not a float field of the message.
    #[error("shuffled_fields names field {field}, which is not a float field of {message}")]
    UnknownField {
        /// The field number.
        field: u32,
        /// The message.
        message: &'static str,
    },
}

/// Field numbers of the float fields (schemas/slope/v1/frame.proto).
pub mod fields {
    /// `ParticleFrame`: x, y, vx, vy, theta, omega.
    pub const PARTICLES: [u32; 6] = [3, 4, 5, 6, 7, 8];
    /// `ParticleFrame` without theta (the default frame, see `McapOptions::full_frames`).
    pub const PARTICLES_LEAN: [u32; 5] = [3, 4, 5, 6, 8];
    /// `ContactFrame`: force_n, force_t, overlap.
    pub const CONTACTS: [u32; 3] = [5, 6, 7];
    /// `ContactFrame` without overlap.
    pub const CONTACTS_LEAN: [u32; 2] = [5, 6];
    /// `BondFrame`: force_n, force_t, moment.
    pub const BONDS: [u32; 3] = [5, 6, 7];
    /// `BondFrame` with tensile_ratio, shear_ratio.
    pub const BONDS_RATIOS: [u32; 5] = [5, 6, 7, 8, 9];
}

/// Shuffles `fields` (all of the same length) into one block.
pub fn shuffle(fields: &[&[f32]]) -> Vec<u8> {
    let total: usize = fields.iter().map(|f| f.len()).sum();
    let mut out = vec![0u8; 4 * total];
    let (p0, rest) = out.split_at_mut(total);
    let (p1, rest) = rest.split_at_mut(total);
    let (p2, p3) = rest.split_at_mut(total);
    for (k, v) in fields.iter().flat_map(|f| f.iter()).enumerate() {
        let b = v.to_le_bytes();
        p0[k] = b[0];
        p1[k] = b[1];
        p2[k] = b[2];
        p3[k] = b[3];
    }
    out
}

/// Splits a shuffled block back into `fields` fields of `n` floats.
pub fn unshuffle(block: &[u8], fields: usize, n: usize) -> Result<Vec<Vec<f32>>, ShuffleError> {
    let total = fields * n;
    if block.len() != 4 * total {
        return Err(ShuffleError::Length {
            len: block.len(),
            fields,
            n,
        });
    }
    let (p0, rest) = block.split_at(total);
    let (p1, rest) = rest.split_at(total);
    let (p2, p3) = rest.split_at(total);
    let all: Vec<f32> = (0..total)
        .map(|k| f32::from_le_bytes([p0[k], p1[k], p2[k], p3[k]]))
        .collect();
    Ok(all
        .chunks(n.max(1))
        .map(<[f32]>::to_vec)
        .take(fields)
        .collect())
}

/// Floats per field of a block of `len` bytes holding `fields` fields.
fn per_field(len: usize, fields: usize) -> Result<usize, ShuffleError> {
    if fields == 0 || !len.is_multiple_of(4 * fields) {
        return Err(ShuffleError::Length {
            len,
            fields,
            n: len / 4 / fields.max(1),
        });
    }
    Ok(len / 4 / fields)
}

/// The float field of a particle frame with field number `k`.
fn particle_field(f: &mut pb::ParticleFrame, k: u32) -> Option<&mut Vec<f32>> {
    Some(match k {
        3 => &mut f.x,
        4 => &mut f.y,
        5 => &mut f.vx,
        6 => &mut f.vy,
        7 => &mut f.theta,
        8 => &mut f.omega,
        _ => return None,
    })
}

/// The float field of a contact frame with field number `k`.
fn contact_field(f: &mut pb::ContactFrame, k: u32) -> Option<&mut Vec<f32>> {
    Some(match k {
        5 => &mut f.force_n,
        6 => &mut f.force_t,
        7 => &mut f.overlap,
        _ => return None,
    })
}

/// The float field of a bond frame with field number `k`.
fn bond_field(f: &mut pb::BondFrame, k: u32) -> Option<&mut Vec<f32>> {
    Some(match k {
        5 => &mut f.force_n,
        6 => &mut f.force_t,
        7 => &mut f.moment,
        8 => &mut f.tensile_ratio,
        9 => &mut f.shear_ratio,
        _ => return None,
    })
}

/// The particle frame with the fields `keep` (field numbers, e.g.
/// [`fields::PARTICLES_LEAN`]) shuffled; the others are dropped.
pub fn pack_particles(f: &pb::ParticleFrame, keep: &[u32]) -> pb::ParticleFrame {
    let all = [&f.x, &f.y, &f.vx, &f.vy, &f.theta, &f.omega];
    let cols = columns(&fields::PARTICLES, &all, keep);
    pb::ParticleFrame {
        step: f.step,
        time: f.time,
        shuffled_f32: shuffle(&cols),
        shuffled_fields: keep.to_vec(),
        ..Default::default()
    }
}

/// The contact frame with the fields `keep` shuffled; the other float fields are dropped.
pub fn pack_contacts(f: &pb::ContactFrame, keep: &[u32]) -> pb::ContactFrame {
    let all = [&f.force_n, &f.force_t, &f.overlap];
    let cols = columns(&fields::CONTACTS, &all, keep);
    pb::ContactFrame {
        step: f.step,
        time: f.time,
        i: f.i.clone(),
        j: f.j.clone(),
        kind: f.kind.clone(),
        shuffled_f32: shuffle(&cols),
        shuffled_fields: keep.to_vec(),
        ..Default::default()
    }
}

/// The columns of `keep` among the fields `all` numbered `numbers` (an
/// unknown number gives an empty column, which unpacking refuses).
fn columns<'a>(numbers: &[u32], all: &[&'a Vec<f32>], keep: &[u32]) -> Vec<&'a [f32]> {
    keep.iter()
        .map(|k| {
            numbers
                .iter()
                .position(|n| n == k)
                .map_or(&[][..], |at| all[at].as_slice())
        })
        .collect()
}

/// The bond frame with force_n, force_t, moment (and the ratios, when
/// `ratios`) shuffled; pairs and the bond-set fields are kept.
pub fn pack_bonds(f: &pb::BondFrame, ratios: bool) -> pb::BondFrame {
    let mut fields: Vec<&[f32]> = vec![&f.force_n, &f.force_t, &f.moment];
    if ratios {
        fields.extend([f.tensile_ratio.as_slice(), f.shear_ratio.as_slice()]);
    }
    pb::BondFrame {
        step: f.step,
        time: f.time,
        i: f.i.clone(),
        j: f.j.clone(),
        shuffled_f32: shuffle(&fields),
        shuffled_fields: if ratios {
            fields::BONDS_RATIOS.to_vec()
        } else {
            fields::BONDS.to_vec()
        },
        intact: f.intact.clone(),
        bond_set_step: f.bond_set_step,
        bond_set_time: f.bond_set_time,
        ..Default::default()
    }
}

/// Moves the columns of `block` into the fields named by `numbers`.
fn restore<M>(
    msg: &mut M,
    block: &[u8],
    numbers: &[u32],
    n: usize,
    message: &'static str,
    field: fn(&mut M, u32) -> Option<&mut Vec<f32>>,
) -> Result<(), ShuffleError> {
    let cols = unshuffle(block, numbers.len(), n)?;
    for (&k, col) in numbers.iter().zip(cols) {
        *field(msg, k).ok_or(ShuffleError::UnknownField { field: k, message })? = col;
    }
    Ok(())
}

/// Restores the float fields of a packed particle frame (no-op if not packed).
pub fn unpack_particles(f: &mut pb::ParticleFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let block = std::mem::take(&mut f.shuffled_f32);
    let numbers = match std::mem::take(&mut f.shuffled_fields) {
        v if v.is_empty() => fields::PARTICLES.to_vec(),
        v => v,
    };
    let n = per_field(block.len(), numbers.len())?;
    restore(f, &block, &numbers, n, "ParticleFrame", particle_field)
}

/// Restores the float fields of a packed contact frame (no-op if not packed).
pub fn unpack_contacts(f: &mut pb::ContactFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let block = std::mem::take(&mut f.shuffled_f32);
    let numbers = match std::mem::take(&mut f.shuffled_fields) {
        v if v.is_empty() => fields::CONTACTS.to_vec(),
        v => v,
    };
    let n = f.i.len();
    restore(f, &block, &numbers, n, "ContactFrame", contact_field)
}

/// Restores the float fields of a packed bond frame (no-op if not packed).
pub fn unpack_bonds(f: &mut pb::BondFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let block = std::mem::take(&mut f.shuffled_f32);
    let numbers = std::mem::take(&mut f.shuffled_fields);
    let (numbers, n) = if numbers.is_empty() {
        // Schema v1: 3 or 5 fields of len(i) floats, told apart by length.
        let n = f.i.len();
        let five = n > 0 && block.len() == 20 * n;
        let numbers = if five {
            fields::BONDS_RATIOS.to_vec()
        } else {
            fields::BONDS.to_vec()
        };
        (numbers, n)
    } else {
        let n = per_field(block.len(), numbers.len())?;
        (numbers, n)
    };
    restore(f, &block, &numbers, n, "BondFrame", bond_field)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shuffle_round_trips_bit_for_bit() {
        let f = pb::ParticleFrame {
            step: 3,
            time: 0.5,
            x: vec![1.0, -0.0, f32::MIN_POSITIVE],
            y: vec![2.0, 3.5, 1e-30],
            vx: vec![0.1; 3],
            vy: vec![0.2; 3],
            theta: vec![7.0; 3],
            omega: vec![-1.0; 3],
            ..Default::default()
        };
        let mut p = pack_particles(&f, &fields::PARTICLES);
        assert!(p.x.is_empty() && p.shuffled_f32.len() == 72);
        unpack_particles(&mut p).unwrap();
        assert_eq!(p, f);
        let c = pb::ContactFrame {
            i: vec![1, 2],
            j: vec![3, 4],
            force_n: vec![1.0, 2.0],
            force_t: vec![0.0; 2],
            overlap: vec![1e-6; 2],
            kind: vec![0, 1],
            ..Default::default()
        };
        let mut q = pack_contacts(&c, &fields::CONTACTS);
        unpack_contacts(&mut q).unwrap();
        assert_eq!(q, c);
        let b = pb::BondFrame {
            i: vec![1],
            j: vec![2],
            force_n: vec![1.0],
            force_t: vec![2.0],
            moment: vec![3.0],
            tensile_ratio: vec![0.5],
            shear_ratio: vec![0.25],
            ..Default::default()
        };
        for ratios in [true, false] {
            let mut r = pack_bonds(&b, ratios);
            unpack_bonds(&mut r).unwrap();
            let want = if ratios {
                b.clone()
            } else {
                pb::BondFrame {
                    tensile_ratio: vec![],
                    shear_ratio: vec![],
                    ..b.clone()
                }
            };
            assert_eq!(r, want);
        }
        // The default frames leave out theta and overlap and say so.
        let mut lean = pack_particles(&f, &fields::PARTICLES_LEAN);
        assert_eq!(lean.shuffled_fields, fields::PARTICLES_LEAN);
        unpack_particles(&mut lean).unwrap();
        assert_eq!(
            lean,
            pb::ParticleFrame {
                theta: vec![],
                ..f.clone()
            }
        );
        let mut lean = pack_contacts(&c, &fields::CONTACTS_LEAN);
        unpack_contacts(&mut lean).unwrap();
        assert_eq!(
            lean,
            pb::ContactFrame {
                overlap: vec![],
                ..c.clone()
            }
        );
        let mut unknown = pb::ParticleFrame {
            shuffled_f32: shuffle(&[&f.x, &f.y]),
            shuffled_fields: vec![3, 99],
            ..Default::default()
        };
        assert!(matches!(
            unpack_particles(&mut unknown),
            Err(ShuffleError::UnknownField { field: 99, .. })
        ));
        let mut bad = pb::ContactFrame {
            i: vec![1],
            shuffled_f32: vec![0; 5],
            ..Default::default()
        };
        assert!(unpack_contacts(&mut bad).is_err());
    }
}
