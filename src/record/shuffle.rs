//! Byte-plane shuffling of a frame's f32 fields: all the first bytes of the
//! floats, then all the second bytes, and so on. Lossless; it puts the sign
//! and exponent bytes (nearly constant across particles) next to each other,
//! which zstd then compresses well: about 40% smaller frames than plain
//! `repeated float` fields (see benches/record.rs).
//!
//! In a message, the block is the `shuffled_f32` field and the repeated
//! float fields it replaces are empty. `Record::decode` unshuffles, so every
//! Rust reader sees plain fields. In Python (numpy):
//! `np.frombuffer(b, "u1").reshape(4, -1).T.copy().view("<f4").reshape(FIELDS, -1)`.

use super::pb;

/// A shuffled block whose length does not fit its message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("shuffled_f32 of {len} bytes does not hold {fields} fields of {n} floats")]
pub struct ShuffleError {
    /// Bytes in the block.
    pub len: usize,
    /// Fields expected.
    pub fields: usize,
    /// Floats per field.
    pub n: usize,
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
        return Err(ShuffleError {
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

/// The particle frame with x, y, vx, vy, theta, omega shuffled.
pub fn pack_particles(f: &pb::ParticleFrame) -> pb::ParticleFrame {
    pb::ParticleFrame {
        step: f.step,
        time: f.time,
        shuffled_f32: shuffle(&[&f.x, &f.y, &f.vx, &f.vy, &f.theta, &f.omega]),
        ..Default::default()
    }
}

/// The contact frame with force_n, force_t, overlap shuffled.
pub fn pack_contacts(f: &pb::ContactFrame) -> pb::ContactFrame {
    pb::ContactFrame {
        step: f.step,
        time: f.time,
        i: f.i.clone(),
        j: f.j.clone(),
        kind: f.kind.clone(),
        shuffled_f32: shuffle(&[&f.force_n, &f.force_t, &f.overlap]),
        ..Default::default()
    }
}

/// The bond frame with force_n, force_t, moment (and the ratios, when
/// `ratios`) shuffled.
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
        ..Default::default()
    }
}

/// Restores the float fields of a packed particle frame (no-op if not packed).
pub fn unpack_particles(f: &mut pb::ParticleFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let n = f.shuffled_f32.len() / 24;
    let mut v = unshuffle(&std::mem::take(&mut f.shuffled_f32), 6, n)?.into_iter();
    for field in [
        &mut f.x,
        &mut f.y,
        &mut f.vx,
        &mut f.vy,
        &mut f.theta,
        &mut f.omega,
    ] {
        *field = v.next().unwrap_or_default();
    }
    Ok(())
}

/// Restores the float fields of a packed contact frame (no-op if not packed).
pub fn unpack_contacts(f: &mut pb::ContactFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let mut v = unshuffle(&std::mem::take(&mut f.shuffled_f32), 3, f.i.len())?.into_iter();
    for field in [&mut f.force_n, &mut f.force_t, &mut f.overlap] {
        *field = v.next().unwrap_or_default();
    }
    Ok(())
}

/// Restores the float fields of a packed bond frame (no-op if not packed).
pub fn unpack_bonds(f: &mut pb::BondFrame) -> Result<(), ShuffleError> {
    if f.shuffled_f32.is_empty() {
        return Ok(());
    }
    let n = f.i.len();
    let fields = if n > 0 && f.shuffled_f32.len() == 20 * n {
        5
    } else {
        3
    };
    let mut v = unshuffle(&std::mem::take(&mut f.shuffled_f32), fields, n)?.into_iter();
    for field in [
        &mut f.force_n,
        &mut f.force_t,
        &mut f.moment,
        &mut f.tensile_ratio,
        &mut f.shear_ratio,
    ] {
        *field = v.next().unwrap_or_default();
    }
    Ok(())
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
        let mut p = pack_particles(&f);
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
        let mut q = pack_contacts(&c);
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
        let mut bad = pb::ContactFrame {
            i: vec![1],
            shuffled_f32: vec![0; 5],
            ..Default::default()
        };
        assert!(unpack_contacts(&mut bad).is_err());
    }
}
