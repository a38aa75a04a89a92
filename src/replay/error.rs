//! Errors of the replay side. Each message names the problem, with its
//! values, and the fix.

/// An error while reading a slope log.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file could not be opened or read.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// The file does not start with the MCAP magic.
    #[error("{path} is not an MCAP file (it does not start with the MCAP magic bytes); give a .mcap log written by `slope-sim record`")]
    NotMcap {
        /// The log path.
        path: String,
    },
    /// A valid MCAP file that is not a slope log.
    #[error("{path} is an MCAP file but not a slope log: {reason}; topics found: {topics}. Slope logs are written by `slope-sim record`")]
    NotSlopeLog {
        /// The log path.
        path: String,
        /// What is missing or foreign.
        reason: String,
        /// The topics (and schema names) in the file.
        topics: String,
    },
    /// The log was written with a newer schema than this build knows.
    #[error("{path} has log schema version {found}, but this slope ({code}) reads versions up to {supported}: upgrade slope to read it")]
    NewerSchema {
        /// The log path.
        path: String,
        /// `Scene.schema_version` of the log.
        found: u32,
        /// The newest version this build reads.
        supported: u32,
        /// This build's version.
        code: &'static str,
    },
    /// No footer or summary: the writer was killed or the file was cut.
    #[error("{path} is truncated or unfinished ({reason}); its complete chunks can be saved: run `slope-topo recover {path} FIXED.mcap`")]
    Unfinished {
        /// The log path.
        path: String,
        /// What is missing.
        reason: String,
    },
    /// A CRC does not match: the file is damaged.
    #[error("{path}: CRC mismatch in {what} (stored {saved:08x}, computed {computed:08x}): the file is damaged; `slope-topo verify {path}` lists the damage and `slope-topo recover {path} FIXED.mcap` keeps the chunks before it")]
    Crc {
        /// The log path.
        path: String,
        /// Which CRC (e.g. `chunk at byte 1234`).
        what: String,
        /// The CRC stored in the file.
        saved: u32,
        /// The CRC computed from the data.
        computed: u32,
    },
    /// The file fails its integrity checks; nothing was read from it.
    #[error("{path} is damaged: {part}; nothing was read from it. `slope-topo verify {path}` lists all the damage, `slope-topo recover {path} FIXED.mcap` keeps every intact chunk{allow}")]
    DamagedLog {
        /// The log path.
        path: String,
        /// The first damaged part found.
        part: Box<super::DamagedPart>,
        /// How `--allow-damaged` helps, or why it cannot.
        allow: &'static str,
    },
    /// A time window that does not intersect the log.
    #[error("window [{:.6} s, {:.6} s) is outside the log, whose messages span [{:.6} s, {:.6} s]; choose a window inside that range",
        crate::record::ns_to_time(*.start_ns), crate::record::ns_to_time(*.end_ns),
        crate::record::ns_to_time(*.log_start_ns), crate::record::ns_to_time(*.log_end_ns))]
    WindowOutside {
        /// Window start, ns.
        start_ns: u64,
        /// Window end (exclusive), ns.
        end_ns: u64,
        /// First log time of the log, ns.
        log_start_ns: u64,
        /// Last log time of the log, ns.
        log_end_ns: u64,
    },
    /// A window whose end is not after its start.
    #[error("empty time window [{start_ns} ns, {end_ns} ns): the end must be after the start")]
    EmptyWindow {
        /// Window start, ns.
        start_ns: u64,
        /// Window end, ns.
        end_ns: u64,
    },
    /// The log lacks a topic the request needs.
    #[error("{path} has no {topic} messages (recorded topics: {recorded}); record it with `--topics` including `{short}`")]
    MissingTopic {
        /// The log path.
        path: String,
        /// The missing topic.
        topic: &'static str,
        /// Its short name.
        short: &'static str,
        /// The topics the log has.
        recorded: String,
    },
    /// A message does not decode with the compiled schema.
    #[error("{path}: the {topic} message at log time {log_time} ns does not decode as {schema}: {source}; the file is damaged or was written by an incompatible program")]
    Decode {
        /// The log path.
        path: String,
        /// Its topic.
        topic: &'static str,
        /// Its schema name.
        schema: &'static str,
        /// Its log time.
        log_time: u64,
        /// The decoding error.
        source: crate::record::DecodeError,
    },
    /// The MCAP structure is damaged.
    #[error("{path}: damaged MCAP structure ({what}): {source}; run `slope-topo verify {path}` for a full report")]
    Mcap {
        /// The log path.
        path: String,
        /// What was being read.
        what: String,
        /// The MCAP library's error.
        source: mcap::McapError,
    },
    /// A record field claims more bytes than its record holds.
    #[error(
        "{path}: damaged MCAP structure ({what}); run `slope-topo verify {path}` for a full report"
    )]
    Damaged {
        /// The log path.
        path: String,
        /// What is wrong.
        what: String,
    },
    /// Recovery refuses to overwrite its input.
    #[error("refusing to write the recovered log over its input {path}; give another output path")]
    SameFile {
        /// The path.
        path: String,
    },
    /// Recovery found nothing readable to save; no file was written.
    #[error("nothing readable could be saved from {path}: {why}; no file was written")]
    NothingSaved {
        /// The input path.
        path: String,
        /// What is missing.
        why: String,
    },
    /// Writing the recovered log failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The output path.
        path: String,
        /// The MCAP writer's error.
        source: mcap::McapError,
    },
}

impl ReplayError {
    pub(crate) fn io(path: &str) -> impl FnOnce(std::io::Error) -> ReplayError + '_ {
        move |source| ReplayError::read(path, source)
    }

    /// Opening or reading the log at `path` failed with `source`.
    pub(crate) fn read(path: &str, source: std::io::Error) -> ReplayError {
        ReplayError::File(crate::files::FileError::read(path, source))
    }

    pub(crate) fn mcap<'a>(
        path: &'a str,
        what: &'a str,
    ) -> impl FnOnce(mcap::McapError) -> ReplayError + 'a {
        move |source| ReplayError::Mcap {
            path: path.to_string(),
            what: what.to_string(),
            source,
        }
    }
}
