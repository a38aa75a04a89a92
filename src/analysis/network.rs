//! The force-chain network of one frame over a region (docs/design.md, Analysis).
//!
//! Rule (the Python check `tools/analyze_check.py` applies the same one):
//! 1. *Links* are particle–particle contacts with compressive normal force
//!    `force_n > 0` and/or intact bonds (`--links`). A bond counts with
//!    `|force_n|`: an intact bond carries load in tension as well as in
//!    compression. With `--links both`, a pair with a contact and a bond is one
//!    link whose force is the larger of the two.
//! 2. *Candidate* links have at least one end whose centre lies in the region.
//!    The force threshold applies to them: `--force-threshold VALUE` keeps
//!    `f ≥ VALUE` (N); `mean` keeps `f ≥` the mean over the candidates (the
//!    strong network). Wall and plate contacts are never links.
//! 3. *Nodes* (`--nodes loaded`, the default) are the particles in the
//!    region that carry at least one kept link (its partner may lie outside
//!    the region); with `--nodes all`, every particle of the region, with or
//!    without a link, so that grains whose chains have vanished stay in the
//!    picture (the paper's H0 "middle layer": "ε slightly greater than 1,
//!    indicating that the particles are separated ... the force chain
//!    disappears").
//! 4. *Edges* are the kept links with both ends in the region.
//!
//! The region is *material* by default: its particles are those whose
//! centres lay in it in the log's first frame (the start of loading),
//! followed wherever they go, so a block that slides out of a fixed box is
//! not read as a change of topology. `--region-frame space` takes, in every
//! frame, the particles whose centres lie in the box then.

use super::region::Region;
use crate::record::pb;
use crate::replay::Frame;
use std::collections::HashMap;

/// Which links make the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Links {
    /// Particle–particle contacts in compression (default).
    #[default]
    Contacts,
    /// Intact bonds.
    Bonds,
    /// Both; one link per pair.
    Both,
}

/// The force cut applied to links.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ForceThreshold {
    /// Every load-bearing link.
    #[default]
    None,
    /// Links with force ≥ this value, N.
    Value(f64),
    /// Links with force ≥ the mean link force of the frame (strong network).
    Mean,
}

impl std::str::FromStr for ForceThreshold {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "mean" => Ok(ForceThreshold::Mean),
            "none" | "0" => Ok(ForceThreshold::None),
            v => v
                .trim_end_matches('N')
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .map(ForceThreshold::Value)
                .ok_or_else(|| {
                    format!("`{s}` is neither `mean` nor a force ≥ 0 in N; write e.g. mean or 0.5")
                }),
        }
    }
}

/// Which region particles are nodes (module doc, rule 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NodeRule {
    /// Particles that carry at least one kept link.
    #[default]
    Loaded,
    /// Every particle of the region.
    All,
}

/// Whether the region follows its particles or stays in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RegionFrame {
    /// The particles in the region at the log's first frame, followed.
    #[default]
    Material,
    /// The particles in the region's box at each frame.
    Space,
}

/// Options of [`build`].
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkOptions {
    /// The region.
    pub region: Region,
    /// Which links.
    pub links: Links,
    /// The force cut.
    pub threshold: ForceThreshold,
    /// Which region particles are nodes.
    pub nodes: NodeRule,
    /// The region's particles when it is material (by particle index);
    /// `None`: those in the box at each frame.
    pub members: Option<Vec<bool>>,
}

impl NetworkOptions {
    /// A spatial region with the default links, no cut, loaded nodes.
    pub fn space(region: Region) -> Self {
        NetworkOptions {
            region,
            links: Links::default(),
            threshold: ForceThreshold::None,
            nodes: NodeRule::Loaded,
            members: None,
        }
    }
}

/// The particles of `p` whose centres lie in `region`.
pub fn members_of(p: &pb::ParticleFrame, region: &Region) -> Vec<bool> {
    (0..p.x.len().min(p.y.len()))
        .map(|i| region.contains(p.x[i] as f64, p.y[i] as f64))
        .collect()
}

/// The network of one frame. Node `k` is particle `ids[k]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Network {
    /// Particle ids of the nodes, ascending.
    pub ids: Vec<u32>,
    /// Node centres, m.
    pub pos: Vec<[f64; 2]>,
    /// Node radii, m.
    pub radius: Vec<f64>,
    /// Largest kept link force of each node (any partner), N.
    pub strongest: Vec<f64>,
    /// Edges `(u, v, force)` between node indices, `u < v`, force in N.
    pub edges: Vec<(u32, u32, f64)>,
    /// The force cut actually used, N (0 without a cut).
    pub cut: f64,
    /// Particles in the region (nodes or not).
    pub region_particles: usize,
}

impl Network {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Mean particle diameter of the nodes, m (0 without nodes).
    pub fn mean_diameter(&self) -> f64 {
        if self.radius.is_empty() {
            return 0.0;
        }
        2.0 * self.radius.iter().sum::<f64>() / self.radius.len() as f64
    }

    /// Mean edge force, N (0 without edges).
    pub fn mean_force(&self) -> f64 {
        if self.edges.is_empty() {
            return 0.0;
        }
        self.edges.iter().map(|e| e.2).sum::<f64>() / self.edges.len() as f64
    }
}

/// The load-bearing links of a frame `(i, j, force)` with `i < j` (step 1).
pub fn links(
    contacts: Option<&pb::ContactFrame>,
    bonds: Option<&pb::BondFrame>,
    which: Links,
) -> Vec<(u32, u32, f64)> {
    let mut map: HashMap<(u32, u32), f64> = HashMap::new();
    let mut put = |i: u32, j: u32, f: f64| {
        if i == j {
            return;
        }
        let key = (i.min(j), i.max(j));
        let e = map.entry(key).or_insert(f);
        *e = e.max(f);
    };
    if which != Links::Bonds {
        if let Some(c) = contacts {
            for k in 0..c.i.len() {
                let particle =
                    c.kind.get(k).copied().unwrap_or(0) == pb::PartnerKind::Particle as i32;
                let f = c.force_n.get(k).copied().unwrap_or(0.0) as f64;
                if particle && f > 0.0 {
                    put(c.i[k], c.j[k], f);
                }
            }
        }
    }
    if which != Links::Contacts {
        if let Some(b) = bonds {
            for k in 0..b.i.len() {
                let f = b.force_n.get(k).copied().unwrap_or(0.0).abs() as f64;
                put(b.i[k], b.j[k], f);
            }
        }
    }
    let mut out: Vec<_> = map.into_iter().map(|((i, j), f)| (i, j, f)).collect();
    out.sort_unstable_by_key(|&(i, j, _)| (i, j));
    out
}

/// Builds the network of `frame` (steps 2–4 of the module rule). `radius` is
/// the scene's per-particle radius; particles without a position are skipped.
pub fn build(frame: &Frame, radius: &[f64], opts: &NetworkOptions) -> Network {
    let p = &frame.particles;
    let n = p.x.len().min(p.y.len());
    let inside: Vec<bool> = match &opts.members {
        Some(m) => (0..n).map(|i| m.get(i).copied().unwrap_or(false)).collect(),
        None => members_of(p, &opts.region),
    };
    let is_in = |i: u32| inside.get(i as usize).copied().unwrap_or(false);
    let all = links(frame.contacts.as_ref(), frame.bonds.as_ref(), opts.links);
    let candidates: Vec<_> = all
        .into_iter()
        .filter(|&(i, j, _)| (i as usize) < n && (j as usize) < n && (is_in(i) || is_in(j)))
        .collect();
    let cut = match opts.threshold {
        ForceThreshold::None => 0.0,
        ForceThreshold::Value(v) => v,
        ForceThreshold::Mean if candidates.is_empty() => 0.0,
        ForceThreshold::Mean => {
            candidates.iter().map(|l| l.2).sum::<f64>() / candidates.len() as f64
        }
    };
    let kept = candidates.into_iter().filter(|l| l.2 >= cut);
    // node index of each particle, u32::MAX when not a node
    let mut strongest: Vec<f64> = vec![f64::NEG_INFINITY; n];
    let mut kept_links = Vec::new();
    for (i, j, f) in kept {
        for x in [i, j] {
            if is_in(x) {
                strongest[x as usize] = strongest[x as usize].max(f);
            }
        }
        if is_in(i) && is_in(j) {
            kept_links.push((i, j, f));
        }
    }
    let mut index = vec![u32::MAX; n];
    let mut net = Network {
        cut,
        region_particles: inside.iter().filter(|&&b| b).count(),
        ..Default::default()
    };
    for i in 0..n {
        if opts.nodes == NodeRule::All && inside[i] && strongest[i] == f64::NEG_INFINITY {
            strongest[i] = 0.0;
        }
        if strongest[i] > f64::NEG_INFINITY {
            index[i] = net.ids.len() as u32;
            net.ids.push(i as u32);
            net.pos.push([p.x[i] as f64, p.y[i] as f64]);
            net.radius.push(radius.get(i).copied().unwrap_or(0.0));
            net.strongest.push(strongest[i]);
        }
    }
    net.edges = kept_links
        .into_iter()
        .map(|(i, j, f)| (index[i as usize], index[j as usize], f))
        .collect();
    net
}
