//! Long-format CSV tables for pandas: `particles.csv` (one row per particle
//! per frame), `links.csv` (one row per contact or intact bond per frame)
//! and `broken_bonds.csv` (one row per bond broken up to the last frame).
//!
//! Values are SI. Floats are written as the shortest decimal that reads
//! back as the same f32 (f64 for times), so `np.float32(column)` gives the
//! log's values exactly; `t` is written the same way in every table, so
//! tables join on it.

use super::{ExportError, FrameView, FrameWriter};
use crate::files::OutFile;
use crate::kinematics::bonds::BrokenBond;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Header of `particles.csv`.
pub const PARTICLES_HEADER: &str = "t,id,x,y,vx,vy,omega";
/// Header of `links.csv`.
pub const LINKS_HEADER: &str = "t,i,j,kind,force_n,force_t";
/// Header of `broken_bonds.csv`.
pub const BROKEN_HEADER: &str = "t,i,j,mode,x,y";

/// The `csv` writer.
pub struct Tables {
    dir: PathBuf,
    particles: OutFile,
    links: OutFile,
    line: String,
}

impl Tables {
    /// Creates the tables in `dir` and writes their headers.
    pub fn create(dir: &Path) -> Result<Tables, ExportError> {
        let mut particles = OutFile::create(dir.join("particles.csv"))?;
        particles.put(format!("{PARTICLES_HEADER}\n").as_bytes())?;
        let mut links = OutFile::create(dir.join("links.csv"))?;
        links.put(format!("{LINKS_HEADER}\n").as_bytes())?;
        Ok(Tables {
            dir: dir.to_path_buf(),
            particles,
            links,
            line: String::new(),
        })
    }
}

impl FrameWriter for Tables {
    fn frame(&mut self, view: &FrameView) -> Result<(), ExportError> {
        let t = view.frame.time;
        let p = &view.frame.particles;
        self.line.clear();
        for k in 0..p.x.len() {
            let _ = writeln!(
                self.line,
                "{t:?},{k},{:?},{:?},{:?},{:?},{:?}",
                p.x[k], p.y[k], p.vx[k], p.vy[k], p.omega[k]
            );
        }
        self.particles.put(self.line.as_bytes())?;
        self.line.clear();
        for l in view.links {
            let _ = writeln!(
                self.line,
                "{t:?},{},{},{},{:?},{:?}",
                l.i,
                l.j,
                l.kind.name(),
                l.force_n,
                l.force_t
            );
        }
        Ok(self.links.put(self.line.as_bytes())?)
    }

    fn finish(self: Box<Self>, all_broken: &[BrokenBond]) -> Result<Vec<PathBuf>, ExportError> {
        let Tables {
            dir,
            particles,
            links,
            ..
        } = *self;
        let mut broken = OutFile::create(dir.join("broken_bonds.csv"))?;
        let mut text = format!("{BROKEN_HEADER}\n");
        for b in all_broken {
            let _ = writeln!(
                text,
                "{:?},{},{},{},{:?},{:?}",
                b.time,
                b.i,
                b.j,
                b.mode.as_str(),
                b.x,
                b.y
            );
        }
        broken.put(text.as_bytes())?;
        Ok(vec![particles.finish()?, links.finish()?, broken.finish()?])
    }
}
