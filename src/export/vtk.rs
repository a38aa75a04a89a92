//! VTK XML PolyData: one `frame_NNNNNN.vtp` per frame and `frames.pvd`,
//! the time series ParaView opens as one animation.
//!
//! Written by hand: the subset is small (points, vertex and line cells,
//! point, cell and field data as base64 binary arrays, and the `.pvd`
//! collection), the one Rust VTK crate (vtkio) has no `.pvd` writer and no
//! stable release since 2021, and the output is read back by VTK's own
//! reader in CI (tools/check_export.py).
//!
//! A frame's points are the particles (point k = particle k), then the
//! points where wall and plate contacts touch their partner, then the
//! midpoints of the bonds broken so far. Its cells are vertices (each
//! particle, each broken bond) followed by lines (each contact, each intact
//! bond); the `kind` cell array tells them apart ([`CellKind`]). Arrays that
//! do not apply to a point or cell hold 0 (point data), −1 (integer cell
//! data) or NaN (float cell data).

use super::links::{Link, LinkKind};
use super::{ExportError, FrameView, FrameWriter};
use crate::files::OutFile;
use crate::kinematics::bonds::{BrokenBond, Mode};
use crate::record::pb;
use base64::Engine as _;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The time series file in the output directory.
pub const PVD_NAME: &str = "frames.pvd";

/// The file of the `k`th exported frame.
pub fn frame_file_name(k: usize) -> String {
    format!("frame_{k:06}.vtp")
}

/// The values of the `kind` cell array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum CellKind {
    /// A vertex at a particle centre.
    Particle = 0,
    /// A line from a particle to its contact partner.
    Contact = 1,
    /// A line between two bonded particles.
    Bond = 2,
    /// A vertex at the midpoint of a broken bond.
    BrokenBond = 3,
}

/// A number type of a VTK data array.
trait Scalar: Copy {
    const VTK: &'static str;
    fn put(self, out: &mut Vec<u8>);
}

macro_rules! scalar {
    ($t:ty, $name:literal) => {
        impl Scalar for $t {
            const VTK: &'static str = $name;
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}
scalar!(f32, "Float32");
scalar!(f64, "Float64");
scalar!(i32, "Int32");
scalar!(i64, "Int64");

/// Appends `<DataArray …>` with `values` (`components` per tuple) as VTK's
/// uncompressed binary: base64 of a UInt64 byte count followed by the data.
/// (Field data needs `NumberOfTuples`; point and cell data ignore it.)
fn data_array<T: Scalar>(xml: &mut String, name: &str, components: usize, values: &[T]) {
    let bytes = std::mem::size_of_val(values);
    let mut raw = Vec::with_capacity(8 + bytes);
    raw.extend_from_slice(&(bytes as u64).to_le_bytes());
    for &v in values {
        v.put(&mut raw);
    }
    let _ = write!(
        xml,
        "<DataArray type=\"{}\" Name=\"{name}\" NumberOfComponents=\"{components}\" NumberOfTuples=\"{}\" format=\"binary\">",
        T::VTK,
        values.len() / components
    );
    xml.push_str(&base64::engine::general_purpose::STANDARD.encode(&raw));
    xml.push_str("</DataArray>\n");
}

/// Vertex or line cells: `connectivity` and end `offsets`.
fn cells(xml: &mut String, tag: &str, connectivity: &[i64], per_cell: i64) {
    let offsets: Vec<i64> = (1..=connectivity.len() as i64 / per_cell)
        .map(|c| c * per_cell)
        .collect();
    let _ = writeln!(xml, "<{tag}>");
    data_array(xml, "connectivity", 1, connectivity);
    data_array(xml, "offsets", 1, &offsets);
    let _ = writeln!(xml, "</{tag}>");
}

/// The `.vtp` text of one frame.
pub fn polydata(radius: &[f64], view: &FrameView) -> String {
    let f = view.frame;
    let n = radius.len();
    let extra: Vec<[f64; 2]> = view.links.iter().filter_map(|l| l.partner_at).collect();
    let broken = view.broken;
    let points_total = n + extra.len() + broken.len();
    let pts = PointArrays::new(radius, view, &extra);
    let (verts, lines) = connectivity(n, extra.len(), view);
    let cells_total = n + broken.len() + view.links.len();
    let cell = CellArrays::new(n, view);

    let mut xml = String::with_capacity(64 * points_total + 64 * cells_total);
    xml.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n<FieldData>\n");
    data_array(&mut xml, "TimeValue", 1, &[f.time]);
    data_array(&mut xml, "step", 1, &[f.step as i64]);
    xml.push_str("</FieldData>\n");
    let _ = writeln!(
        xml,
        "<Piece NumberOfPoints=\"{points_total}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        n + broken.len(),
        view.links.len()
    );
    pts.write_point_data(&mut xml);
    cell.write(&mut xml);
    xml.push_str("<Points>\n");
    data_array(&mut xml, "Points", 3, &pts.points);
    xml.push_str("</Points>\n");
    cells(&mut xml, "Verts", &verts, 1);
    cells(&mut xml, "Lines", &lines, 2);
    xml.push_str("</Piece>\n</PolyData>\n</VTKFile>\n");
    xml
}

/// The points (particles, contact points, broken-bond midpoints) and their
/// point data; past the particles every array holds 0 (`id` −1).
struct PointArrays {
    points: Vec<f32>,
    radius: Vec<f32>,
    velocity: Vec<f32>,
    speed: Vec<f32>,
    omega: Vec<f32>,
    id: Vec<i32>,
}

impl PointArrays {
    fn new(radius: &[f64], view: &FrameView, extra: &[[f64; 2]]) -> Self {
        let p = &view.frame.particles;
        let n = radius.len();
        let broken = view.broken;
        let points_total = n + extra.len() + broken.len();
        let mut points: Vec<f32> = Vec::with_capacity(3 * points_total);
        for k in 0..n {
            points.extend([p.x[k], p.y[k], 0.0]);
        }
        for q in extra
            .iter()
            .copied()
            .chain(broken.iter().map(|b| [b.x, b.y]))
        {
            points.extend([q[0] as f32, q[1] as f32, 0.0]);
        }
        let pad = points_total - n;
        let padded = |v: Vec<f32>| -> Vec<f32> {
            v.into_iter().chain(std::iter::repeat_n(0.0, pad)).collect()
        };
        let mut velocity: Vec<f32> = (0..n).flat_map(|k| [p.vx[k], p.vy[k], 0.0]).collect();
        velocity.resize(3 * points_total, 0.0);
        PointArrays {
            points,
            radius: padded(radius.iter().map(|&r| r as f32).collect()),
            velocity,
            speed: padded(
                (0..n)
                    .map(|k| (p.vx[k] as f64).hypot(p.vy[k] as f64) as f32)
                    .collect(),
            ),
            omega: padded(p.omega.clone()),
            id: (0..points_total)
                .map(|k| if k < n { k as i32 } else { -1 })
                .collect(),
        }
    }

    fn write_point_data(&self, xml: &mut String) {
        xml.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
        data_array(xml, "radius", 1, &self.radius);
        data_array(xml, "velocity", 3, &self.velocity);
        data_array(xml, "speed", 1, &self.speed);
        data_array(xml, "omega", 1, &self.omega);
        data_array(xml, "id", 1, &self.id);
        xml.push_str("</PointData>\n");
    }
}

/// Cells: vertices (particles, broken bonds), then lines (contacts, bonds);
/// a contact with a wall or the plate ends at its own extra point.
fn connectivity(n: usize, extra: usize, view: &FrameView) -> (Vec<i64>, Vec<i64>) {
    let first_broken = (n + extra) as i64;
    let verts: Vec<i64> = (0..n as i64)
        .chain((0..view.broken.len() as i64).map(|b| first_broken + b))
        .collect();
    let mut lines: Vec<i64> = Vec::with_capacity(2 * view.links.len());
    let mut next_extra = n as i64;
    for l in view.links {
        let to = if l.partner_at.is_some() {
            next_extra += 1;
            next_extra - 1
        } else {
            l.j as i64
        };
        lines.extend([l.i as i64, to]);
    }
    (verts, lines)
}

/// The cell data, one entry per cell in [`connectivity`]'s order.
struct CellArrays {
    kind: Vec<i32>,
    partner: Vec<i32>,
    i: Vec<i32>,
    j: Vec<i32>,
    force_n: Vec<f32>,
    force_t: Vec<f32>,
    break_time: Vec<f64>,
    break_mode: Vec<i32>,
}

impl CellArrays {
    fn new(n: usize, view: &FrameView) -> Self {
        let total = n + view.broken.len() + view.links.len();
        let mut c = CellArrays {
            kind: Vec::with_capacity(total),
            partner: Vec::with_capacity(total),
            i: Vec::with_capacity(total),
            j: Vec::with_capacity(total),
            force_n: Vec::with_capacity(total),
            force_t: Vec::with_capacity(total),
            break_time: Vec::with_capacity(total),
            break_mode: Vec::with_capacity(total),
        };
        for k in 0..n {
            c.kind.push(CellKind::Particle as i32);
            c.partner.push(-1);
            c.i.push(k as i32);
            c.j.push(-1);
            c.force_n.push(f32::NAN);
            c.force_t.push(f32::NAN);
            c.break_time.push(f64::NAN);
            c.break_mode.push(-1);
        }
        for b in view.broken {
            c.kind.push(CellKind::BrokenBond as i32);
            c.partner.push(-1);
            c.i.push(b.i as i32);
            c.j.push(b.j as i32);
            c.force_n.push(f32::NAN);
            c.force_t.push(f32::NAN);
            c.break_time.push(b.time);
            c.break_mode.push(mode_code(b));
        }
        for l in view.links {
            c.kind.push(link_cell(l) as i32);
            c.partner.push(l.kind.partner_code());
            c.i.push(l.i as i32);
            c.j.push(l.j as i32);
            c.force_n.push(l.force_n);
            c.force_t.push(l.force_t);
            c.break_time.push(f64::NAN);
            c.break_mode.push(-1);
        }
        c
    }

    fn write(&self, xml: &mut String) {
        xml.push_str("<CellData Scalars=\"kind\">\n");
        data_array(xml, "kind", 1, &self.kind);
        data_array(xml, "partner", 1, &self.partner);
        data_array(xml, "i", 1, &self.i);
        data_array(xml, "j", 1, &self.j);
        data_array(xml, "force_n", 1, &self.force_n);
        data_array(xml, "force_t", 1, &self.force_t);
        data_array(xml, "break_time", 1, &self.break_time);
        data_array(xml, "break_mode", 1, &self.break_mode);
        xml.push_str("</CellData>\n");
    }
}

fn link_cell(l: &Link) -> CellKind {
    match l.kind {
        LinkKind::Bond => CellKind::Bond,
        _ => CellKind::Contact,
    }
}

/// `BondBreakMode` of the schema: 1 tension, 2 shear, 0 not recorded.
fn mode_code(b: &BrokenBond) -> i32 {
    match b.mode {
        Mode::Tension => pb::BondBreakMode::Tension as i32,
        Mode::Shear => pb::BondBreakMode::Shear as i32,
        Mode::Unknown => pb::BondBreakMode::BreakModeUnspecified as i32,
    }
}

/// The `.pvd` text: one data set per frame, with its time.
pub fn collection(entries: &[(f64, String)]) -> String {
    let mut xml = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for (t, file) in entries {
        let _ = writeln!(
            xml,
            "<DataSet timestep=\"{t:?}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        );
    }
    xml.push_str("</Collection>\n</VTKFile>\n");
    xml
}

/// The `vtk` writer: a `.vtp` per frame, the `.pvd` at the end.
pub struct VtkSeries {
    dir: PathBuf,
    radius: Vec<f64>,
    entries: Vec<(f64, String)>,
    files: Vec<PathBuf>,
}

impl VtkSeries {
    /// A series in `dir` for frames of `scene`.
    pub fn create(dir: &Path, scene: &pb::Scene) -> Result<VtkSeries, ExportError> {
        Ok(VtkSeries {
            dir: dir.to_path_buf(),
            radius: scene.radius.clone(),
            entries: Vec::new(),
            files: Vec::new(),
        })
    }
}

impl FrameWriter for VtkSeries {
    fn frame(&mut self, view: &FrameView) -> Result<(), ExportError> {
        let name = frame_file_name(self.entries.len());
        let mut out = OutFile::create(self.dir.join(&name))?;
        out.put(polydata(&self.radius, view).as_bytes())?;
        self.files.push(out.finish()?);
        self.entries.push((view.frame.time, name));
        Ok(())
    }

    fn finish(mut self: Box<Self>, _: &[BrokenBond]) -> Result<Vec<PathBuf>, ExportError> {
        let mut out = OutFile::create(self.dir.join(PVD_NAME))?;
        out.put(collection(&self.entries).as_bytes())?;
        self.files.push(out.finish()?);
        Ok(self.files)
    }
}
