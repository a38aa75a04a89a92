//! Errors of `slope-sim study`; each names the value and the fix.

/// A boxed error with its chain of causes (from the stages the study calls).
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// An error that stops a study before or while it writes its report.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A letter in `--positions` that is not a load position.
    #[error("unknown load position `{text}` in --positions; valid: {valid}")]
    UnknownPosition {
        /// The offending item.
        text: String,
        /// The valid letters with their x.
        valid: String,
    },
    /// The same position twice in `--positions`.
    #[error("load position {letter} is given twice in --positions")]
    DuplicatePosition {
        /// The repeated letter.
        letter: String,
    },
    /// An option value that cannot be used.
    #[error("{option} `{text}`: {reason}")]
    BadOption {
        /// The option.
        option: &'static str,
        /// Its value.
        text: String,
        /// What is wrong and what to write instead.
        reason: String,
    },
    /// The output directory cannot be created or written.
    #[error("cannot write to the output directory {}: {}; pick a writable --out", .0.path.display(), .0.source)]
    OutputDir(crate::files::FileError),
    /// A report or record file could not be written.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// The packed log given with `--from` cannot start the runs.
    #[error("--from {path} cannot start the load positions")]
    Source {
        /// The log.
        path: String,
        /// Why.
        #[source]
        source: Cause,
    },
    /// The preparation (natural accumulation) failed.
    #[error("preparing the paper's slope failed")]
    Prepare {
        /// Why.
        #[source]
        source: Cause,
    },
    /// The engine fingerprint's canonical run failed.
    #[error("the engine fingerprint cannot be computed")]
    Fingerprint {
        /// Why.
        #[source]
        source: Cause,
    },
    /// Records of another engine, and mixed engines not accepted.
    #[error("{list}the summary is not written: rerun the stale records ({hint}), or summarize them as they are with --accept-mixed (the summary then says so)")]
    StaleRecords {
        /// Each stale record with its rerun command.
        list: String,
        /// How to rerun them all.
        hint: String,
    },
    /// `study collect` of a directory that is not an emitted study.
    #[error("cannot collect {dir}: {reason}; a study's jobs are emitted with `slope-sim study paper ... --emit-jobs DIR`")]
    NotEmitted {
        /// The directory.
        dir: String,
        /// What is wrong.
        reason: String,
    },
}
