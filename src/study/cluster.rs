//! A study's jobs for a Slurm cluster (`--emit-jobs DIR`): the manifest
//! (`jobs.txt`, one exact command per job, and `jobs.json`), `study.json`
//! (what `study collect` rebuilds the report from), and the batch scripts
//! in `slurm/`: the packings as one job array, the runs as a second array
//! that starts once every packing is prepared (`afterok`), one CPU per task,
//! one log per task in `logs/`. It takes any study's jobs and what the study
//! is, not one study's arguments. Every path it writes is absolute, so a
//! task finds its inputs from whatever directory the scheduler starts it in.

use super::ensemble::write_manifest;
use super::job::{shell_quote, Job};
use super::spec::StudySpec;
use super::StudyError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file of an emitted study that `study collect` reads first.
pub const STUDY_FILE: &str = "study.json";

/// The scheduler's settings of every task.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// `--partition`; `None`: the cluster's default.
    pub partition: Option<String>,
    /// `--account`; `None`: the user's default.
    pub account: Option<String>,
    /// `--time` of each task, in Slurm's syntax (e.g. `01:00:00`).
    pub time: String,
    /// `--mem` of each task, in Slurm's syntax (e.g. `1G`).
    pub mem: String,
}

impl SlurmOptions {
    /// Checks the values that go into the `#SBATCH` lines.
    pub fn validate(&self) -> Result<(), StudyError> {
        let name_ok = |v: &str| {
            !v.is_empty()
                && v.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        };
        for (option, v) in [
            ("--slurm-partition", &self.partition),
            ("--slurm-account", &self.account),
        ] {
            if let Some(v) = v.as_deref().filter(|v| !name_ok(v)) {
                return Err(StudyError::BadOption {
                    option,
                    text: v.to_string(),
                    reason: "a Slurm name holds letters, digits, `-`, `_` and `.`, e.g. main"
                        .into(),
                });
            }
        }
        let time_ok = !self.time.is_empty()
            && self
                .time
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
            && self.time.starts_with(|c: char| c.is_ascii_digit());
        if !time_ok {
            return Err(StudyError::BadOption {
                option: "--slurm-time",
                text: self.time.clone(),
                reason: "write Slurm's time, e.g. 30 (minutes), 01:00:00 or 1-00:00:00".into(),
            });
        }
        let digits = self.mem.trim_end_matches(['K', 'M', 'G', 'T']);
        if digits.is_empty()
            || !digits.chars().all(|c| c.is_ascii_digit())
            || self.mem.len() - digits.len() > 1
        {
            return Err(StudyError::BadOption {
                option: "--slurm-mem",
                text: self.mem.clone(),
                reason: "write Slurm's memory, e.g. 800M or 2G".into(),
            });
        }
        Ok(())
    }
}

/// Where and how to emit.
#[derive(Debug, Clone, PartialEq)]
pub struct EmitOptions {
    /// The study's directory (absolute): the jobs write their outputs under it.
    pub dir: PathBuf,
    /// The `slope-sim` every command runs (absolute, visible on the nodes).
    pub program: String,
    /// The scheduler's settings.
    pub slurm: SlurmOptions,
}

/// `study.json`: the study and the program its commands run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmittedStudy {
    /// The `slope-sim` of the commands.
    pub program: String,
    /// What the study is.
    pub study: StudySpec,
}

/// One of the two job arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Array {
    /// The packings (`slope-sim prepare`).
    Prepare,
    /// The runs (`slope-sim study job`).
    Runs,
}

impl Array {
    /// The array a job belongs to.
    pub fn of(j: &Job) -> Array {
        match j {
            Job::Prepare { .. } => Array::Prepare,
            Job::Run(_) => Array::Runs,
        }
    }

    /// `prepare` or `runs`.
    pub fn name(self) -> &'static str {
        match self {
            Array::Prepare => "prepare",
            Array::Runs => "runs",
        }
    }

    /// Its batch script.
    pub fn script(self, dir: &Path) -> PathBuf {
        dir.join("slurm").join(format!("{}.sbatch", self.name()))
    }

    /// The log of its task `index`.
    pub fn log(self, dir: &Path, index: usize) -> PathBuf {
        dir.join("logs")
            .join(format!("{}-{index}.log", self.name()))
    }
}

/// The jobs in manifest order (the packings first, each kind in plan order)
/// with each one's array and index in it.
pub fn ordered(jobs: &[Job]) -> Vec<(Array, usize, &Job)> {
    let mut out = Vec::with_capacity(jobs.len());
    for a in [Array::Prepare, Array::Runs] {
        for (i, j) in jobs.iter().filter(|j| Array::of(j) == a).enumerate() {
            out.push((a, i, j));
        }
    }
    out
}

/// What [`emit`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Emitted {
    /// Jobs in the packings' array.
    pub prepares: usize,
    /// Jobs in the runs' array.
    pub runs: usize,
    /// The script that submits both arrays.
    pub submit: PathBuf,
}

fn write(path: &Path, text: &str) -> Result<(), StudyError> {
    Ok(crate::files::write_text(path, text)?)
}

fn mkdir(path: &Path) -> Result<(), StudyError> {
    crate::files::create_dir(path).map_err(StudyError::OutputDir)
}

/// A path that goes into an `#SBATCH` line (which no shell unquotes).
fn plain_path(p: &Path) -> Result<String, StudyError> {
    let s = p.display().to_string();
    if shell_quote(&s) != s {
        return Err(StudyError::BadOption {
            option: "--emit-jobs",
            text: s,
            reason: "Slurm's #SBATCH lines cannot hold spaces or quotes; pick a directory of plain names".into(),
        });
    }
    Ok(s)
}

/// The batch script of one array: task `i` runs line `offset + i + 1` of
/// `jobs.txt` and its log says which task it was and how it ended.
fn batch_script(a: Array, n: usize, offset: usize, dir: &str, o: &SlurmOptions) -> String {
    let what = match a {
        Array::Prepare => "packings (slope-sim prepare)",
        Array::Runs => "runs (slope-sim study job)",
    };
    let opt = |key: &str, v: &Option<String>, flag: &str, default: &str| match v {
        Some(v) => format!("#SBATCH --{key}={v}\n"),
        None => format!(
            "##SBATCH --{key}=NAME   ({default}; name one here or emit again with {flag})\n"
        ),
    };
    format!(
        "#!/bin/bash
# The study's {n} {what} as one Slurm job array: task i runs line
# {first}+i of {dir}/jobs.txt, on one CPU (every job runs on one thread).
# Written by `slope-sim ... --emit-jobs`; submit both arrays with submit.sh.
# For a real cluster: the partition, account, time limit and memory below
# (emit again with --slurm-partition, --slurm-account, --slurm-time and
# --slurm-mem, or edit these lines; docs/cluster.md).
#SBATCH --job-name=slope-{name}
#SBATCH --array=0-{last}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem={mem}
#SBATCH --time={time}
#SBATCH --output={dir}/logs/{name}-%a.log
{partition}{account}
task=\"${{SLURM_ARRAY_TASK_ID:?is not set: submit this script with sbatch (see submit.sh)}}\"
line=$(({offset} + task + 1))
cmd=$(sed -n \"${{line}}p\" {dir}/jobs.txt)
echo \"slope job: SLURM_ARRAY_JOB_ID=${{SLURM_ARRAY_JOB_ID:-}} SLURM_ARRAY_TASK_ID=${{task}} host=$(hostname) jobs.txt line ${{line}}\"
echo \"command: ${{cmd}}\"
if [ -z \"$cmd\" ]; then
    echo \"error: {dir}/jobs.txt has no line ${{line}}; emit the study again\"
    echo \"exit status: 2\"
    exit 2
fi
eval \"$cmd\"
status=$?
echo \"exit status: ${{status}}\"
exit \"$status\"
",
        first = offset + 1,
        name = a.name(),
        last = n.saturating_sub(1),
        mem = o.mem,
        time = o.time,
        partition = opt("partition", &o.partition, "--slurm-partition", "none: the cluster's default"),
        account = opt("account", &o.account, "--slurm-account", "none: your default account"),
    )
}

/// The script that submits the arrays: the runs start after every packing
/// is prepared, and are cancelled if a packing fails. Extra arguments go to
/// each `sbatch`. Prints the job ids.
fn submit_script(dir: &str, prepares: usize, runs: usize) -> String {
    let mut s = format!(
        "#!/bin/bash
# Submits the study in {dir}: {}the runs' array ({runs} tasks).
# Extra arguments go to each sbatch (e.g. --partition=NAME). Prints the job ids.
set -euo pipefail
",
        if prepares > 0 {
            format!("the packings' array ({prepares} tasks), then after it ")
        } else {
            String::new()
        }
    );
    if prepares > 0 {
        s.push_str(&format!(
            "prep=$(sbatch --parsable \"$@\" {dir}/slurm/prepare.sbatch)
prep=${{prep%%;*}}
runs=$(sbatch --parsable --dependency=afterok:\"$prep\" --kill-on-invalid-dep=yes \"$@\" {dir}/slurm/runs.sbatch)
echo \"$prep ${{runs%%;*}}\"
"
        ));
    } else {
        s.push_str(&format!(
            "runs=$(sbatch --parsable \"$@\" {dir}/slurm/runs.sbatch)
echo \"${{runs%%;*}}\"
"
        ));
    }
    s
}

/// Writes the manifest, `study.json` and the batch scripts into `o.dir`,
/// and creates the directories the jobs write into. Runs nothing.
pub fn emit(jobs: &[Job], study: &StudySpec, o: &EmitOptions) -> Result<Emitted, StudyError> {
    o.slurm.validate()?;
    let dir = plain_path(&o.dir)?;
    for sub in ["slurm", "logs"] {
        mkdir(&o.dir.join(sub))?;
    }
    let order = ordered(jobs);
    for (_, _, j) in &order {
        if let Job::Prepare { out, .. } = j {
            if let Some(parent) = out.parent() {
                mkdir(parent)?;
            }
        }
    }
    let manifest: Vec<Job> = order.iter().map(|(_, _, j)| (*j).clone()).collect();
    write_manifest(&o.dir, &manifest, &o.program)?;
    let emitted = EmittedStudy {
        program: o.program.clone(),
        study: study.clone(),
    };
    write(
        &o.dir.join(STUDY_FILE),
        &(serde_json::to_string_pretty(&emitted).unwrap_or_default() + "\n"),
    )?;
    let count = |a| order.iter().filter(|(x, _, _)| *x == a).count();
    let (prepares, runs) = (count(Array::Prepare), count(Array::Runs));
    let script = Array::Prepare.script(&o.dir);
    if prepares > 0 {
        write(
            &script,
            &batch_script(Array::Prepare, prepares, 0, &dir, &o.slurm),
        )?;
    } else if script.exists() {
        // A stale script of an earlier emit would prepare what no run reads.
        std::fs::remove_file(&script).map_err(|e| crate::files::FileError::new(&script, e))?;
    }
    write(
        &Array::Runs.script(&o.dir),
        &batch_script(Array::Runs, runs, prepares, &dir, &o.slurm),
    )?;
    let submit = o.dir.join("slurm").join("submit.sh");
    write(&submit, &submit_script(&dir, prepares, runs))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&submit, std::fs::Permissions::from_mode(0o755));
    }
    Ok(Emitted {
        prepares,
        runs,
        submit,
    })
}

/// What the task log of a job says, if there is one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TaskLog {
    /// No log: the task never started (or the job ran by hand).
    Absent,
    /// The log has no exit status: the task is running, or the scheduler
    /// killed it (time or memory limit, node failure).
    Unfinished,
    /// The command's exit status.
    Exited(i32),
}

impl TaskLog {
    /// Reads the log of task `index` of `a`.
    pub fn read(dir: &Path, a: Array, index: usize) -> TaskLog {
        let Ok(text) = std::fs::read_to_string(a.log(dir, index)) else {
            return TaskLog::Absent;
        };
        text.lines()
            .rev()
            .find_map(|l| l.strip_prefix("exit status: "))
            .and_then(|v| v.trim().parse().ok())
            .map_or(TaskLog::Unfinished, TaskLog::Exited)
    }

    /// A short description for the collect report.
    pub fn describe(&self) -> String {
        match self {
            TaskLog::Absent => "no task log".into(),
            TaskLog::Unfinished => {
                "the task log has no exit status (still running, or killed by a time or memory limit)"
                    .into()
            }
            TaskLog::Exited(s) => format!("the task exited with status {s}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slurm() -> SlurmOptions {
        SlurmOptions {
            partition: None,
            account: None,
            time: "01:00:00".into(),
            mem: "1G".into(),
        }
    }

    #[test]
    fn script_is_an_array_over_its_manifest_lines() {
        let mut o = slurm();
        let s = batch_script(Array::Runs, 4, 2, "/s", &o);
        assert!(s.contains("#SBATCH --array=0-3\n"), "{s}");
        assert!(s.contains("#SBATCH --cpus-per-task=1\n"), "{s}");
        assert!(s.contains("line=$((2 + task + 1))"), "{s}");
        assert!(s.contains("#SBATCH --output=/s/logs/runs-%a.log\n"), "{s}");
        // no partition given: a comment shows where it goes, no directive
        assert!(s.contains("##SBATCH --partition=NAME"), "{s}");
        assert!(!s.contains("\n#SBATCH --partition"), "{s}");
        o.partition = Some("gpu-short".into());
        o.account = Some("geo01".into());
        let s = batch_script(Array::Prepare, 1, 0, "/s", &o);
        assert!(s.contains("\n#SBATCH --partition=gpu-short\n"), "{s}");
        assert!(s.contains("\n#SBATCH --account=geo01\n"), "{s}");
        assert!(s.contains("#SBATCH --array=0-0\n"), "{s}");
    }

    #[test]
    fn submit_chains_the_runs_after_the_packings() {
        let s = submit_script("/s", 2, 8);
        assert!(s.contains("--dependency=afterok:\"$prep\""), "{s}");
        assert!(s.contains("/s/slurm/prepare.sbatch") && s.contains("/s/slurm/runs.sbatch"));
        let s = submit_script("/s", 0, 8);
        assert!(
            !s.contains("prepare.sbatch") && !s.contains("dependency"),
            "{s}"
        );
    }

    #[test]
    fn bad_scheduler_values_name_the_option() {
        let bad = |f: &dyn Fn(&mut SlurmOptions)| {
            let mut o = slurm();
            f(&mut o);
            o.validate().unwrap_err().to_string()
        };
        assert!(bad(&|o| o.partition = Some("a b".into())).starts_with("--slurm-partition"));
        assert!(bad(&|o| o.account = Some("x\n#SBATCH".into())).starts_with("--slurm-account"));
        assert!(bad(&|o| o.time = "1h".into()).starts_with("--slurm-time"));
        assert!(bad(&|o| o.mem = "lots".into()).starts_with("--slurm-mem"));
        assert!(bad(&|o| o.mem = "1GG".into()).starts_with("--slurm-mem"));
        let mut o = slurm();
        o.mem = "800M".into();
        o.time = "1-00:00:00".into();
        assert!(o.validate().is_ok());
        assert!(plain_path(Path::new("/a b")).is_err() && plain_path(Path::new("/a/b")).is_ok());
    }
}
