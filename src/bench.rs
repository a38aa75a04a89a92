//! `slope-sim bench`: particle-steps per second on the LIGGGHTS peer scene
//! (settle, then a timed gravity segment A and a timed plate segment B), for
//! each thread count, and the cost per step against particle count.

use crate::config::Scene;
use crate::presets;
use crate::sim::{World, WorldOptions};
use clap::Args;
use nalgebra::Vector2;
use std::time::Instant;

/// Benchmark options.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Settling steps before the timed segments (LIGGGHTS peer: 200000).
    #[arg(long, default_value_t = 200_000)]
    pub settle: u64,
    /// Steps of each timed segment (LIGGGHTS peer: 50000).
    #[arg(long, default_value_t = 50_000)]
    pub steps: u64,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Particle counts for the scaling table (empty = skip).
    #[arg(long, value_delimiter = ',', default_value = "1000,4000,16000,64000")]
    pub scaling: Vec<usize>,
    /// Steps per scaling point.
    #[arg(long, default_value_t = 2_000)]
    pub scaling_steps: u64,
}

/// One timed segment.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Threads.
    pub threads: usize,
    /// "A gravity" or "B plate".
    pub name: &'static str,
    /// Steps timed.
    pub steps: u64,
    /// Wall seconds.
    pub seconds: f64,
    /// Particle-steps per second.
    pub rate: f64,
    /// Contacts at the end.
    pub contacts: usize,
}

fn contacts(w: &World) -> usize {
    w.pairs.out.iter().filter(|o| o.overlap > 0.0).count()
}

/// Settle the peer slope and time segments A (gravity) and B (plate down at 0.02 m/s).
pub fn peer_slope(
    threads: usize,
    settle: u64,
    steps: u64,
) -> anyhow::Result<(Vec<Segment>, World)> {
    let scene = Scene::resolve(presets::liggghts_slope())?;
    let n = scene.particles.len() as f64;
    let mut w = World::new(
        scene,
        WorldOptions {
            threads,
            ..WorldOptions::default()
        },
    )?;
    w.run_steps(settle)?;
    let mut out = Vec::new();
    let mut timed = |w: &mut World, name: &'static str| -> anyhow::Result<()> {
        let t = Instant::now();
        w.run_steps(steps)?;
        let seconds = t.elapsed().as_secs_f64();
        out.push(Segment {
            threads,
            name,
            steps,
            seconds,
            rate: n * steps as f64 / seconds,
            contacts: contacts(w),
        });
        Ok(())
    };
    timed(&mut w, "A gravity (settled)")?;
    // Plate 50 um above the highest sphere, moving down from now on (as the peer input).
    let top = (0..w.p.len())
        .map(|k| w.p.pos[k].y + w.p.radius[k])
        .fold(f64::MIN, f64::max);
    w.place_plate(Vector2::new(0.035, top + 50e-6), w.time, f64::INFINITY);
    timed(&mut w, "B plate")?;
    Ok((out, w))
}

/// Cost per step of a settled lattice pile of n particles: (n, threads, us/step, ns per particle-step).
pub fn scaling_point(n: usize, threads: usize, steps: u64) -> anyhow::Result<(usize, f64)> {
    let scene = Scene::resolve(presets::lattice_pile(n))?;
    let n_actual = scene.particles.len();
    let mut w = World::new(
        scene,
        WorldOptions {
            threads,
            ..WorldOptions::default()
        },
    )?;
    w.run_steps(steps)?;
    let t = Instant::now();
    w.run_steps(steps)?;
    Ok((n_actual, t.elapsed().as_secs_f64() / steps as f64))
}

/// Run the benchmark and print the tables.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    println!("# slope-sim bench: LIGGGHTS peer slope (1637 spheres, Hertz-Mindlin + CDT, dt = 2.0844e-6 s = 0.2 T_R)");
    println!(
        "# settle {} steps, then A and B of {} steps each",
        args.settle, args.steps
    );
    println!("| threads | segment | steps | seconds | particle-steps/s | contacts |");
    println!("|---|---|---|---|---|---|");
    for &th in &args.threads {
        let (segs, _) = peer_slope(th, args.settle, args.steps)?;
        for s in segs {
            println!(
                "| {} | {} | {} | {:.2} | {:.2} M | {} |",
                s.threads,
                s.name,
                s.steps,
                s.seconds,
                s.rate / 1e6,
                s.contacts
            );
        }
    }
    if !args.scaling.is_empty() {
        println!();
        println!("| particles | threads | us per step | ns per particle-step |");
        println!("|---|---|---|---|");
        for &n in &args.scaling {
            for &th in &args.threads {
                let (na, s) = scaling_point(n, th, args.scaling_steps)?;
                println!(
                    "| {} | {} | {:.1} | {:.1} |",
                    na,
                    th,
                    s * 1e6,
                    s * 1e9 / na as f64
                );
            }
        }
    }
    Ok(())
}
