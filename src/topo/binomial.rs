//! The combinatorial number system (Bauer 2021, §5.1): a k-simplex with vertices
//! `v_k > … > v_0` is the integer `Σ_i C(v_i, i+1)`, so simplices need no storage and
//! vertices are recovered greedily.

/// A simplex index in the combinatorial number system.
pub type Index = u64;

/// Table of binomial coefficients `C(x, k)` for `x ≤ n`, `k ≤ k_max`.
#[derive(Debug, Clone)]
pub struct Binomial {
    n: usize,
    k_max: usize,
    // row-major by k: table[k * (n + 1) + x] = C(x, k)
    table: Vec<Index>,
}

impl Binomial {
    /// Precomputes `C(x, k)` for `0 ≤ x ≤ n` and `0 ≤ k ≤ k_max` (Pascal's rule, saturating).
    pub fn new(n: usize, k_max: usize) -> Self {
        let w = n + 1;
        let mut table = vec![0; w * (k_max + 1)];
        for x in 0..=n {
            table[x] = 1;
            for k in 1..=k_max.min(x) {
                let a: Index = table[(k - 1) * w + x - 1];
                let b = if k < x { table[k * w + x - 1] } else { 0 };
                table[k * w + x] = a.saturating_add(b);
            }
        }
        Binomial { n, k_max, table }
    }

    /// `C(x, k)`; zero when `x < k`.
    #[inline(always)]
    pub fn get(&self, x: usize, k: usize) -> Index {
        debug_assert!(x <= self.n && k <= self.k_max);
        // SAFETY-free fast path: the bounds hold by construction of every caller.
        self.table[k * (self.n + 1) + x]
    }

    /// Index of the simplex with the given vertices (any order, distinct).
    pub fn encode(&self, vertices: &[u32]) -> Index {
        let mut v: Vec<u32> = vertices.to_vec();
        v.sort_unstable();
        v.iter()
            .enumerate()
            .map(|(i, &x)| self.get(x as usize, i + 1))
            .sum()
    }

    /// Largest vertex `v < top` with `C(v, k) ≤ idx` (binary search, as in Ripser).
    #[inline]
    fn max_vertex(&self, idx: Index, k: usize, top: usize) -> usize {
        let row = &self.table[k * (self.n + 1)..k * (self.n + 1) + top];
        // C(·, k) is non-decreasing in x, so this is a partition point.
        row.partition_point(|&c| c <= idx) - 1
    }

    /// The two vertices `[v, u]` (`v < u`) of edge `idx = C(u,2) + v`, in closed
    /// form: `u = ⌊(1 + √(1 + 8·idx)) / 2⌋`, corrected for rounding.
    #[inline]
    pub fn decode_edge(&self, idx: Index) -> [u32; 2] {
        let mut u = ((1.0 + (1.0 + 8.0 * idx as f64).sqrt()) / 2.0) as u64;
        while u * (u.saturating_sub(1)) / 2 > idx {
            u -= 1;
        }
        while (u + 1) * u / 2 <= idx {
            u += 1;
        }
        [(idx - u * (u - 1) / 2) as u32, u as u32]
    }

    /// Writes the `dim + 1` vertices of simplex `idx` into `out` in ascending order.
    pub fn decode_into(&self, mut idx: Index, dim: usize, out: &mut [u32]) {
        let mut top = self.n;
        if dim >= 1 {
            for k in (3..=dim + 1).rev() {
                let v = self.max_vertex(idx, k, top);
                out[k - 1] = v as u32;
                idx -= self.get(v, k);
                top = v;
            }
            // the last two vertices form an edge index: closed form, no search
            let e = self.decode_edge(idx);
            out[0] = e[0];
            out[1] = e[1];
            return;
        }
        for k in (1..=dim + 1).rev() {
            let v = self.max_vertex(idx, k, top);
            out[k - 1] = v as u32;
            idx -= self.get(v, k);
            top = v;
        }
    }

    /// The vertices of simplex `idx` of dimension `dim`, ascending.
    pub fn decode(&self, idx: Index, dim: usize) -> Vec<u32> {
        let mut out = vec![0; dim + 1];
        self.decode_into(idx, dim, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_values() {
        let b = Binomial::new(10, 4);
        assert_eq!(b.get(5, 2), 10);
        assert_eq!(b.get(10, 4), 210);
        assert_eq!(b.get(3, 4), 0);
        assert_eq!(b.get(0, 0), 1);
    }

    #[test]
    fn large_fits_u64() {
        let b = Binomial::new(5000, 4);
        assert_eq!(b.get(5000, 3), 20_820_835_000);
        assert_eq!(b.get(5000, 4), 26_010_428_123_750);
    }

    #[test]
    fn decode_round_trips_every_simplex() {
        let n = 9;
        let b = Binomial::new(n, 4);
        for dim in 0..=3usize {
            // enumerate all (dim+1)-subsets in index order: indices are 0..C(n, dim+1)
            let count = b.get(n, dim + 1);
            for idx in 0..count {
                let v = b.decode(idx, dim);
                assert!(v.windows(2).all(|w| w[0] < w[1]), "{v:?}");
                assert!(v.iter().all(|&x| (x as usize) < n));
                assert_eq!(b.encode(&v), idx);
            }
        }
    }

    #[test]
    fn edge_decode_closed_form() {
        let b = Binomial::new(70_000, 2);
        // C(69_999, 2) = 2_449_895_001 and C(70_000, 2) = 2_449_965_000 bracket the top row
        for idx in (0..5000).chain([2_449_895_000, 2_449_895_001, 2_449_895_002, 2_449_964_999]) {
            let mut v = [0u32; 2];
            b.decode_into(idx, 1, &mut v);
            assert_eq!(b.decode_edge(idx), v, "idx {idx}");
        }
    }

    #[test]
    fn encode_matches_formula() {
        let b = Binomial::new(100, 3);
        // {2, 5, 7}: C(7,3) + C(5,2) + C(2,1) = 35 + 10 + 2
        assert_eq!(b.encode(&[7, 2, 5]), 47);
        assert_eq!(b.decode(47, 2), vec![2, 5, 7]);
    }
}
