//! The exact W1 (line sweep for a common birth, network simplex otherwise)
//! against the dense Hungarian oracle, and the bottleneck against its
//! definition (both in `oracle`), on random diagrams shaped like the ones
//! `analyze` sees: independent draws, perturbed copies (consecutive
//! frames), shared points, values on a coarse grid (many ties), dense
//! lattice-like clouds near the diagonal, and the edge cases (empty sides,
//! duplicates, infinite bars).

use super::oracle::{bottleneck_reference, wasserstein1_hungarian};
use super::{bottleneck, wasserstein1};
use crate::geom::rng::SplitMix64;
use crate::topo::Bar;

/// `v` rounded to a multiple of `grid` (unchanged when `grid` is 0).
fn on_grid(v: f64, grid: f64) -> f64 {
    if grid > 0.0 {
        (v / grid).round() * grid
    } else {
        v
    }
}

/// Births 0 (`common`) or in [1, 1.2]; lengths in [0.01, 1]; values rounded
/// to multiples of `grid` when it is non-zero.
fn diagram(rng: &mut SplitMix64, n: usize, common: bool, grid: f64) -> Vec<Bar> {
    let q = |v: f64| on_grid(v, grid);
    (0..n)
        .map(|_| {
            let b = if common {
                0.0
            } else {
                q(1.0 + 0.2 * rng.uniform())
            };
            let len = q(0.01 + rng.uniform()).max(grid).max(0.01);
            Bar::new(b, b + len)
        })
        .collect()
}

/// A copy of `a` as the next frame would give it: most points moved by up to
/// `jitter`, some kept exactly, some dropped, a few new ones.
fn next_frame(rng: &mut SplitMix64, a: &[Bar], common: bool, jitter: f64) -> Vec<Bar> {
    let mut out = Vec::new();
    for x in a {
        match rng.next_u64() % 10 {
            0 => {}                // dropped
            1 | 2 => out.push(*x), // unchanged
            _ => {
                let b = if common {
                    x.birth
                } else {
                    x.birth + jitter * rng.signed()
                };
                let d = (x.death + jitter * rng.signed()).max(b + 1e-3);
                out.push(Bar::new(b, d));
            }
        }
    }
    let extra = (rng.next_u64() % 4) as usize;
    out.extend(diagram(rng, extra, common, 0.0));
    out
}

fn check(a: &[Bar], b: &[Bar]) {
    let (fast, oracle) = (wasserstein1(a, b), wasserstein1_hungarian(a, b));
    assert!(
        (fast - oracle).abs() <= 1e-9 * oracle.max(1.0),
        "W1 {fast} vs Hungarian {oracle}\nA = {a:?}\nB = {b:?}"
    );
    let swapped = wasserstein1(b, a);
    assert!(
        (swapped - fast).abs() <= 1e-9 * fast.max(1.0),
        "W1 not symmetric: {fast} vs {swapped}"
    );
}

#[test]
fn w1_matches_the_hungarian_on_small_random_diagrams() {
    let mut rng = SplitMix64::new(2024);
    for it in 0..3000 {
        let common = it % 2 == 0;
        let grid = [0.0, 0.05, 0.25][it % 3];
        let na = (rng.next_u64() % 9) as usize;
        let nb = (rng.next_u64() % 9) as usize;
        let a = diagram(&mut rng, na, common, grid);
        let b = if it % 4 < 2 {
            diagram(&mut rng, nb, common, grid)
        } else {
            next_frame(&mut rng, &a, common, 0.05)
        };
        check(&a, &b);
    }
}

#[test]
fn w1_matches_the_hungarian_on_frame_sized_diagrams() {
    let mut rng = SplitMix64::new(77);
    for it in 0..24 {
        let common = it % 2 == 0;
        let n = 50 + (rng.next_u64() % 250) as usize;
        let a = diagram(&mut rng, n, common, if it % 3 == 0 { 0.01 } else { 0.0 });
        let jitter = [0.002, 0.02, 0.2][it % 3];
        let b = next_frame(&mut rng, &a, common, jitter);
        check(&a, &b);
        let c = diagram(&mut rng, n / 2, common, 0.0);
        check(&a, &c);
    }
}

#[test]
fn w1_of_one_birth_with_the_other_births_moved_takes_the_flow_path() {
    // the same diagrams with one birth moved off 0 leave the line sweep for
    // the min-cost flow; both must agree with the oracle
    let mut rng = SplitMix64::new(5);
    for _ in 0..200 {
        let n = 1 + (rng.next_u64() % 10) as usize;
        let a = diagram(&mut rng, n, true, 0.0);
        let mut b = next_frame(&mut rng, &a, true, 0.1);
        check(&a, &b);
        if let Some(x) = b.first_mut() {
            x.birth += 1e-3;
        }
        check(&a, &b);
    }
}

#[test]
fn w1_and_bottleneck_hand_values() {
    // one pair 0.2 apart beats deleting both (0.5 + 0.6)
    let a = [Bar::new(0.0, 1.0)];
    let b = [Bar::new(0.0, 1.2)];
    assert!((wasserstein1(&a, &b) - 0.2).abs() < 1e-15);
    // far apart: both to the diagonal
    let a = [Bar::new(0.0, 0.2)];
    let b = [Bar::new(5.0, 5.4)];
    assert!((wasserstein1(&a, &b) - 0.3).abs() < 1e-15);
    assert!((bottleneck(&a, &b) - 0.2).abs() < 1e-15);
    // identical diagrams, in another order, with duplicates: exactly 0
    let a = [Bar::new(1.0, 1.5), Bar::new(1.0, 1.5), Bar::new(1.1, 2.0)];
    let b = [a[2], a[0], a[1]];
    assert_eq!(wasserstein1(&a, &b), 0.0);
    // three points on a line against two: the middle one is deleted
    let a = [Bar::new(0.0, 1.0), Bar::new(0.0, 1.1), Bar::new(0.0, 1.2)];
    let b = [Bar::new(0.0, 1.0), Bar::new(0.0, 1.2)];
    assert!((wasserstein1(&a, &b) - 0.55).abs() < 1e-12);
}

#[test]
fn bottleneck_matches_the_definition_on_random_diagrams() {
    let mut rng = SplitMix64::new(99);
    for it in 0..600 {
        let common = it % 2 == 0;
        let grid = [0.0, 0.05, 0.25][it % 3];
        let na = (rng.next_u64() % 14) as usize;
        let nb = (rng.next_u64() % 14) as usize;
        let a = diagram(&mut rng, na, common, grid);
        let b = if it % 4 < 2 {
            diagram(&mut rng, nb, common, grid)
        } else {
            next_frame(&mut rng, &a, common, [0.001, 0.05][it % 2])
        };
        let (fast, reference) = (bottleneck(&a, &b), bottleneck_reference(&a, &b));
        assert_eq!(fast, reference, "bottleneck\nA = {a:?}\nB = {b:?}");
        assert_eq!(bottleneck(&b, &a), fast, "bottleneck not symmetric");
    }
}

/// Diagrams shaped like the H1 of a dense lattice (the `analyze` bench):
/// every point within `box_` of (1, 1), just above the diagonal, so nearly
/// every pair is profitable and the flow is far from a nearest-neighbour one.
fn lattice_like(rng: &mut SplitMix64, n: usize, box_: f64, grid: f64) -> Vec<Bar> {
    let q = |v: f64| on_grid(v, grid);
    (0..n)
        .map(|_| {
            let b = 1.0 + q(box_ * rng.signed());
            let len = q(box_ * rng.uniform()).max(1e-6);
            Bar::new(b, b + len)
        })
        .collect()
}

#[test]
fn w1_matches_the_hungarian_on_lattice_like_diagrams() {
    let mut rng = SplitMix64::new(31);
    for it in 0..40 {
        let n = 20 + (rng.next_u64() % 180) as usize;
        let grid = [0.0, 1e-3, 0.0, 4e-3][it % 4];
        let a = lattice_like(&mut rng, n, 0.02, grid);
        let m = n + (rng.next_u64() % 11) as usize - 5;
        let b = lattice_like(&mut rng, m, 0.02, grid);
        check(&a, &b);
        let c = next_frame(&mut rng, &a, false, 1e-3);
        check(&a, &c);
    }
}

#[test]
fn bottleneck_matches_the_definition_on_lattice_like_diagrams() {
    let mut rng = SplitMix64::new(32);
    for it in 0..150 {
        let n = 1 + (rng.next_u64() % 16) as usize;
        let grid = [0.0, 2e-3][it % 2];
        let a = lattice_like(&mut rng, n, 0.02, grid);
        let b = if it % 3 == 0 {
            next_frame(&mut rng, &a, false, 1e-3)
        } else {
            let m = n + (rng.next_u64() % 3) as usize;
            lattice_like(&mut rng, m, 0.02, grid)
        };
        let (fast, reference) = (bottleneck(&a, &b), bottleneck_reference(&a, &b));
        assert_eq!(fast, reference, "bottleneck\nA = {a:?}\nB = {b:?}");
        assert_eq!(bottleneck(&b, &a), fast, "bottleneck not symmetric");
    }
}

#[test]
fn distances_of_empty_one_sided_duplicate_and_infinite_diagrams() {
    let none: [Bar; 0] = [];
    assert_eq!(wasserstein1(&none, &none), 0.0);
    assert_eq!(bottleneck(&none, &none), 0.0);
    // one side empty: everything goes to the diagonal
    let a = [Bar::new(1.0, 1.5), Bar::new(1.2, 2.0), Bar::new(0.0, 0.4)];
    assert!((wasserstein1(&a, &none) - (0.25 + 0.4 + 0.2)).abs() < 1e-15);
    assert!((wasserstein1(&none, &a) - (0.25 + 0.4 + 0.2)).abs() < 1e-15);
    assert_eq!(bottleneck(&a, &none), 0.4);
    assert_eq!(bottleneck(&none, &a), 0.4);
    // infinite bars and bars shorter than MIN_PERSISTENCE are left out
    let inf = [Bar::new(0.0, f64::INFINITY), Bar::new(1.0, 1.0 + 1e-12)];
    let with_inf: Vec<Bar> = a.iter().chain(&inf).copied().collect();
    assert_eq!(wasserstein1(&with_inf, &a), 0.0);
    assert_eq!(bottleneck(&with_inf, &a), 0.0);
    assert_eq!(wasserstein1(&inf, &none), 0.0);
    assert_eq!(bottleneck(&inf, &none), 0.0);
    // duplicated points on both sides, unequal multiplicities: the extra
    // copies go to the diagonal or to the nearby point
    let b = [
        Bar::new(1.0, 1.5),
        Bar::new(1.0, 1.5),
        Bar::new(1.0, 1.5),
        Bar::new(1.21, 2.0),
    ];
    let c = [Bar::new(1.0, 1.5), Bar::new(1.2, 2.0), Bar::new(1.2, 2.0)];
    check(&b, &c);
    check(&c, &b);
    // every point of a dense lattice-like diagram duplicated
    let mut rng = SplitMix64::new(8);
    let d = lattice_like(&mut rng, 60, 0.02, 0.0);
    let dd: Vec<Bar> = d.iter().chain(&d).copied().collect();
    let e = lattice_like(&mut rng, 90, 0.02, 0.0);
    check(&dd, &e);
    assert_eq!(
        bottleneck(&dd, &e),
        bottleneck_reference(&dd, &e),
        "bottleneck with duplicates"
    );
}
