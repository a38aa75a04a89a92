//! `cargo bench --bench dem`: particle-steps per second of the DEM on the
//! LIGGGHTS peer slope (short settle, then the timed gravity and plate
//! segments), 1 and 2 threads, then the cost of each contact-model slot on a
//! settled 1000-particle pile. `slope-sim bench` runs the full-length version
//! (`--slots` for the slot table, `--large` adds 100 000 particles to the
//! scaling table) and `tools/bench_vs_liggghts.sh` puts LIGGGHTS beside it.
fn main() {
    let (settle, steps) = (20_000, 20_000);
    println!("| threads | segment | steps | seconds | particle-steps/s |");
    println!("|---|---|---|---|---|");
    for threads in [1, 2] {
        match slope::bench::peer_slope(threads, settle, steps, false) {
            Ok((segments, _)) => {
                for s in segments {
                    println!(
                        "| {} | {} | {} | {:.2} | {:.2} M |",
                        s.threads,
                        s.name,
                        s.steps,
                        s.seconds,
                        s.rate / 1e6
                    );
                }
            }
            Err(e) => {
                eprintln!("bench failed: {e:#}");
                std::process::exit(1);
            }
        }
    }
    println!();
    println!("| slot variant (1000-particle pile, 1 thread) | us per step | contacts | bonds |");
    println!("|---|---|---|---|");
    match slope::bench::slot_costs(1_000, 500, 3) {
        Ok(rows) => {
            for r in rows {
                println!(
                    "| {} | {:.1} | {} | {} |",
                    r.variant,
                    r.seconds_per_step * 1e6,
                    r.contacts,
                    r.bonds
                );
            }
        }
        Err(e) => {
            eprintln!("bench failed: {e:#}");
            std::process::exit(1);
        }
    }
}
