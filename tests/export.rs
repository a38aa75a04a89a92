//! `slope-topo export`: the VTK and CSV files hold the log's frames, the
//! window and `--every` select as in `analyze`, both float encodings export
//! the same tables, and bad input gets a one-line error. (CI also reads the
//! files back with VTK and pandas: tools/check_export.py.)

use base64::Engine as _;
use slope::export::vtk::CellKind;
use slope::export::{export, ExportFormat, ExportOptions};
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{time_to_ns, McapOptions, McapSink};
use slope::replay::window::{select_frames, WindowSpec};
use slope::replay::{Frame, Log, Window};
use std::path::{Path, PathBuf};

fn committed_run() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-b-short/run.mcap")
}

fn options(format: ExportFormat, out: &Path) -> ExportOptions {
    ExportOptions {
        format,
        window: WindowSpec::Range(0.0, 1e9),
        every: 1,
        out: out.to_path_buf(),
        progress: false,
    }
}

fn frames(log: &Path) -> Vec<Frame> {
    Log::open(log)
        .unwrap()
        .frames(Window::ALL)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

/// The value of attribute `name` in the first tag of `xml` that has it.
fn attribute<'a>(xml: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let at = xml.find(&key).unwrap_or_else(|| panic!("no {name}")) + key.len();
    &xml[at..at + xml[at..].find('"').unwrap()]
}

/// The bytes of the binary `<DataArray Name="name">` (after its UInt64 byte count).
fn array_bytes(xml: &str, name: &str) -> Vec<u8> {
    let at = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let start = at + xml[at..].find('>').unwrap() + 1;
    let end = start + xml[start..].find("</DataArray>").unwrap();
    let raw = base64::engine::general_purpose::STANDARD
        .decode(&xml[start..end])
        .unwrap();
    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(raw.len(), 8 + len, "{name}: byte count");
    raw[8..].to_vec()
}

fn f32s(xml: &str, name: &str) -> Vec<f32> {
    array_bytes(xml, name)
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

fn i32s(xml: &str, name: &str) -> Vec<i32> {
    array_bytes(xml, name)
        .chunks_exact(4)
        .map(|b| i32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

#[test]
fn vtk_frames_hold_the_logs_particles_contacts_bonds_and_broken_bonds() {
    let dir = tempfile::tempdir().unwrap();
    let r = export(&committed_run(), &options(ExportFormat::Vtk, dir.path())).unwrap();
    let log_frames = frames(&committed_run());
    assert_eq!(r.frames, log_frames.len());
    assert_eq!(r.files.len(), log_frames.len() + 1);
    let pvd = std::fs::read_to_string(dir.path().join("frames.pvd")).unwrap();
    let sets: Vec<&str> = pvd.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(sets.len(), log_frames.len());
    let n = Log::open(committed_run()).unwrap().scene().radius.len();
    // The run starts from the committed packing: every bond it formed is
    // intact or broken in every frame.
    let packed = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap");
    let formed = frames(&packed)[0].bonds.as_ref().unwrap().i.len();
    assert!(formed > 3000, "{formed} bonds in the packing");
    let mut broken_seen = 0;
    for (set, f) in sets.iter().zip(&log_frames) {
        assert_eq!(attribute(set, "timestep").parse::<f64>().unwrap(), f.time);
        let xml = std::fs::read_to_string(dir.path().join(attribute(set, "file"))).unwrap();
        let kind = i32s(&xml, "kind");
        let count = |k: CellKind| kind.iter().filter(|&&c| c == k as i32).count();
        let contacts = f.contacts.as_ref().unwrap();
        let bonds = f.bonds.as_ref().unwrap();
        let stats = f.stats.as_ref().unwrap();
        assert_eq!(count(CellKind::Particle), n);
        assert_eq!(count(CellKind::Contact), contacts.i.len());
        assert_eq!(count(CellKind::Bond), bonds.i.len());
        // Broken so far: the stats' count, and the bonds missing from the frame.
        let broken = count(CellKind::BrokenBond);
        assert_eq!(broken, stats.n_bonds_broken as usize);
        assert_eq!(bonds.i.len() + broken, formed);
        assert!(broken >= broken_seen);
        broken_seen = broken;
        assert_eq!(
            attribute(&xml, "NumberOfLines").parse::<usize>().unwrap(),
            contacts.i.len() + bonds.i.len()
        );
        // Point k is particle k, with the log's f32 values.
        let points = f32s(&xml, "Points");
        let velocity = f32s(&xml, "velocity");
        let p = &f.particles;
        for k in 0..n {
            assert_eq!(&points[3 * k..3 * k + 3], &[p.x[k], p.y[k], 0.0]);
            assert_eq!(&velocity[3 * k..3 * k + 3], &[p.vx[k], p.vy[k], 0.0]);
        }
        assert_eq!(&f32s(&xml, "omega")[..n], &p.omega[..]);
        // Lines: contacts in the log's order, then bonds.
        let force_n = f32s(&xml, "force_n");
        let first_line = n + broken;
        assert_eq!(
            &force_n[first_line..first_line + contacts.i.len()],
            &contacts.force_n[..]
        );
        assert_eq!(
            &force_n[first_line + contacts.i.len()..],
            &bonds.force_n[..]
        );
        assert!(force_n[..first_line].iter().all(|v| v.is_nan()));
    }
    assert!(broken_seen > 0, "the committed run breaks bonds");
    assert_eq!(r.broken_bonds, broken_seen);
}

#[test]
fn csv_rows_are_the_frames_the_window_and_every_select_as_in_analyze() {
    let dir = tempfile::tempdir().unwrap();
    let spec: WindowSpec = "10ms..40ms".parse().unwrap();
    let opts = ExportOptions {
        window: spec,
        every: 2,
        ..options(ExportFormat::Csv, dir.path())
    };
    let r = export(&committed_run(), &opts).unwrap();
    let log = Log::open(committed_run()).unwrap();
    let want = select_frames(&log, spec, 2).unwrap();
    assert_eq!(want.len(), 4); // 10, 20, 30, 40 ms of 5 ms frames
    assert_eq!(r.frames, want.len());
    let by_time: Vec<Frame> = frames(&committed_run())
        .into_iter()
        .filter(|f| want.contains(&time_to_ns(f.time).unwrap()))
        .collect();

    let particles = std::fs::read_to_string(dir.path().join("particles.csv")).unwrap();
    let mut lines = particles.lines();
    assert_eq!(lines.next(), Some("t,id,x,y,vx,vy,omega"));
    let n = log.scene().radius.len();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n * want.len());
    for (f, chunk) in by_time.iter().zip(rows.chunks(n)) {
        let p = &f.particles;
        for (k, row) in chunk.iter().enumerate() {
            let c: Vec<&str> = row.split(',').collect();
            assert_eq!(c[0].parse::<f64>().unwrap(), f.time);
            assert_eq!(c[1].parse::<usize>().unwrap(), k);
            let v: Vec<f32> = c[2..].iter().map(|s| s.parse().unwrap()).collect();
            assert_eq!(v, [p.x[k], p.y[k], p.vx[k], p.vy[k], p.omega[k]], "{row}");
        }
    }

    let links = std::fs::read_to_string(dir.path().join("links.csv")).unwrap();
    let mut lines = links.lines();
    assert_eq!(lines.next(), Some("t,i,j,kind,force_n,force_t"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let expected: usize = by_time
        .iter()
        .map(|f| f.contacts.as_ref().unwrap().i.len() + f.bonds.as_ref().unwrap().i.len())
        .sum();
    assert_eq!(rows.len(), expected);
    let last = by_time.last().unwrap();
    let last_t = format!("{:?}", last.time);
    let last_rows: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == last_t).collect();
    let bonds = last.bonds.as_ref().unwrap();
    let bond_rows: Vec<&&Vec<&str>> = last_rows.iter().filter(|r| r[3] == "bond").collect();
    assert_eq!(bond_rows.len(), bonds.i.len());
    for (row, k) in bond_rows.iter().zip(0..) {
        assert_eq!(row[1].parse::<u32>().unwrap(), bonds.i[k]);
        assert_eq!(row[2].parse::<u32>().unwrap(), bonds.j[k]);
        assert_eq!(row[4].parse::<f32>().unwrap(), bonds.force_n[k]);
        assert_eq!(row[5].parse::<f32>().unwrap(), bonds.force_t[k]);
    }
    assert!(last_rows.iter().any(|r| r[3] == "particle"));
    assert!(last_rows.iter().any(|r| r[3] == "plate"));

    // Every bond broken up to the last exported frame.
    let broken = std::fs::read_to_string(dir.path().join("broken_bonds.csv")).unwrap();
    let mut lines = broken.lines();
    assert_eq!(lines.next(), Some("t,i,j,mode,x,y"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(
        rows.len(),
        last.stats.as_ref().unwrap().n_bonds_broken as usize
    );
    assert!(rows
        .iter()
        .all(|r| r.contains(",tension,") || r.contains(",shear,")));
}

#[test]
fn a_plain_and_a_compact_log_export_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let syn = Synthetic::new(SyntheticRun {
        frames: 6,
        events_per_frame: 2,
        ..Default::default()
    });
    let mut outputs = Vec::new();
    for compact in [false, true] {
        let log = dir.path().join(format!("{compact}.mcap"));
        let mut sink = McapSink::create(
            &log,
            McapOptions {
                shuffle_floats: compact,
                ..Default::default()
            },
        )
        .unwrap();
        syn.record(&mut sink).unwrap();
        drop(sink);
        let mut files = Vec::new();
        for format in [ExportFormat::Csv, ExportFormat::Vtk] {
            let out = dir.path().join(format!("{compact}-{format:?}"));
            let r = export(&log, &options(format, &out)).unwrap();
            assert_eq!(r.frames, 6);
            for f in r.files {
                files.push((
                    f.file_name().unwrap().to_owned(),
                    std::fs::read(&f).unwrap(),
                ));
            }
        }
        outputs.push(files);
    }
    assert!(outputs[0].len() > 8);
    assert!(
        outputs[0] == outputs[1],
        "the two encodings export differently"
    );
}

fn topo(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_slope-topo"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_input_gets_one_line_that_names_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let log = committed_run();
    let log = log.to_str().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let a_file = dir.path().join("file");
    std::fs::write(&a_file, "x").unwrap();
    let not_mcap = a_file.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["export", log, "--out", out], "--format"),
        (
            vec!["export", log, "--format", "vtu", "--out", out],
            "possible values: vtk, csv",
        ),
        (
            vec![
                "export", log, "--format", "csv", "--window", "2s..3s", "--out", out,
            ],
            "outside the log",
        ),
        (
            vec![
                "export", log, "--format", "csv", "--window", "3s..2s", "--out", out,
            ],
            "the range end comes before its start",
        ),
        (
            vec!["export", not_mcap, "--format", "csv", "--out", out],
            "not an MCAP file",
        ),
        (
            vec!["export", log, "--format", "vtk", "--out", not_mcap],
            "cannot write",
        ),
    ];
    for (args, want) in cases {
        let (code, err) = topo(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(want) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    let (code, err) = topo(&[
        "export", log, "--format", "csv", "--window", "20ms", "--out", out, "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let rows = std::fs::read_to_string(dir.path().join("out/particles.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 1637);
}
