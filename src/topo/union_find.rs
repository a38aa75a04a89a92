//! Disjoint sets for H0 (Bauer 2021, §4): each root remembers the earliest birth of
//! its component, so merging applies the elder rule directly.

/// Union–find over vertices `0..n` with per-component birth values.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<u32>,
    birth: Vec<f64>,
}

impl UnionFind {
    /// `n` singleton components with the given births.
    pub fn new(births: &[f64]) -> Self {
        UnionFind {
            parent: (0..births.len() as u32).collect(),
            birth: births.to_vec(),
        }
    }

    /// Root of `x`'s component (path halving).
    #[inline]
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let g = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = g;
            x = g;
        }
        x
    }

    /// Birth of the component whose root is `root`.
    #[inline]
    pub fn birth(&self, root: u32) -> f64 {
        self.birth[root as usize]
    }

    /// Merges two distinct roots; the younger one (later birth, then larger index)
    /// dies. Returns the dying root.
    #[inline]
    pub fn link(&mut self, a: u32, b: u32) -> u32 {
        debug_assert_ne!(a, b);
        let (ba, bb) = (self.birth[a as usize], self.birth[b as usize]);
        let (old, young) = if ba < bb || (ba == bb && a < b) {
            (a, b)
        } else {
            (b, a)
        };
        self.parent[young as usize] = old;
        young
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_and_elder_rule() {
        let mut uf = UnionFind::new(&[0.0, 0.5, 0.2, 0.0]);
        let (a, b) = (uf.find(1), uf.find(2));
        assert_eq!(uf.link(a, b), 1, "vertex 1 is younger");
        assert_eq!(uf.find(1), 2);
        let (a, b) = (uf.find(1), uf.find(0));
        assert_eq!(uf.link(a, b), 2);
        assert_eq!(uf.find(1), 0);
        assert_eq!(uf.find(2), 0);
        assert_ne!(uf.find(3), uf.find(1));
        let r = uf.find(1);
        assert_eq!(uf.birth(r), 0.0);
        assert_eq!(uf.len(), 4);
    }

    #[test]
    fn long_chain_compresses() {
        let n = 10_000;
        let mut uf = UnionFind::new(&vec![0.0; n]);
        for i in 1..n as u32 {
            let (a, b) = (uf.find(i - 1), uf.find(i));
            uf.link(a, b);
        }
        let r = uf.find(0);
        assert!((0..n as u32).all(|i| uf.find(i) == r));
    }
}
