//! Probe of the team's cut: the peer scene (`--preset liggghts-slope`) with
//! its particles listed in rows (y, x, the preset's order, as gen_slope.py)
//! or in columns (x, y). A team splits the particles by index, so rows put
//! the two members' cut across the 240 mm width (~79 grains) and columns
//! across the height (~30). Four worlds (two orders, 1 and 2 threads), each
//! settled 150 000 steps and loaded 5 000, then timed in interleaved rounds
//! of 20 000 steps. Results are README, Benchmarks (session 9).
//! Usage: cargo run --release --example order_probe
use slope::bench::{lower_peer_plate, peer_world};
use slope::config::raw::RawParticles;
use slope::sim::World;
use std::time::Instant;

fn world(by_x: bool, threads: usize) -> anyhow::Result<World> {
    let mut raw = slope::presets::liggghts_slope();
    if let RawParticles::List { positions, .. } = &mut raw.particles[0] {
        if by_x {
            positions.sort_by(|a, b| {
                (a[0], a[1])
                    .partial_cmp(&(b[0], b[1]))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
        }
    }
    let mut w = peer_world(raw, threads)?;
    w.run_steps(150_000)?;
    lower_peer_plate(&mut w);
    w.run_steps(5_000)?;
    Ok(w)
}

fn main() -> anyhow::Result<()> {
    let mut ws = Vec::new();
    for by_x in [false, true] {
        for t in [1, 2] {
            ws.push((by_x, t, world(by_x, t)?));
        }
    }
    for round in 0..6 {
        for (by_x, t, w) in ws.iter_mut() {
            w.set_phase_timing(true);
            let s = Instant::now();
            w.run_steps(20_000)?;
            let us = s.elapsed().as_secs_f64() * 1e6 / 20_000.0;
            let Some(ph) = w.phase_times() else {
                anyhow::bail!("no phase times although timing is on");
            };
            let kick = ph.per_step_us(ph.kick_s);
            let members: Vec<String> = ph
                .force_member_s
                .iter()
                .map(|m| format!("{:.1}", ph.per_step_us(*m)))
                .collect();
            println!(
                "round {round} {} t{t}: {us:.1} us/step (kick {kick:.1}, members {})",
                if *by_x { "x-sorted" } else { "y-sorted" },
                members.join("/")
            );
            w.set_phase_timing(false);
        }
    }
    Ok(())
}
