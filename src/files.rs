//! Files that name their path in every error: [`OutFile`], a buffered
//! output file, and [`FileError`], the error each module's error enum wraps
//! (`#[error(transparent)] File(#[from] FileError)`), so the path and the
//! cause are said the same way everywhere, for reading and for writing.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Opening or reading a file, or creating, writing or finishing one, failed.
#[derive(Debug, thiserror::Error)]
#[error("{}", match .reading {
    true => format!("cannot read {}: {source}", path.display()),
    false => format!("cannot write {}: {source}; check that its directory exists and is writable", path.display()),
})]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// Whether it failed to read (else to write).
    pub reading: bool,
    /// The I/O error.
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    /// Writing `path` failed with `source`.
    pub fn new(path: impl AsRef<Path>, source: std::io::Error) -> FileError {
        FileError {
            path: path.as_ref().to_path_buf(),
            reading: false,
            source,
        }
    }

    /// Opening or reading `path` failed with `source`.
    pub fn read(path: impl AsRef<Path>, source: std::io::Error) -> FileError {
        FileError {
            path: path.as_ref().to_path_buf(),
            reading: true,
            source,
        }
    }
}

/// Writes `text` to `path` whole.
pub fn write_text(path: impl AsRef<Path>, text: &str) -> Result<(), FileError> {
    std::fs::write(path.as_ref(), text).map_err(|e| FileError::new(path, e))
}

/// Creates the directory `path` and its parents.
pub fn create_dir(path: impl AsRef<Path>) -> Result<(), FileError> {
    std::fs::create_dir_all(path.as_ref()).map_err(|e| FileError::new(path, e))
}

/// A buffered output file that names itself in its errors.
pub struct OutFile {
    path: PathBuf,
    w: std::io::BufWriter<std::fs::File>,
}

impl OutFile {
    /// Creates (truncates) `path`.
    pub fn create(path: impl AsRef<Path>) -> Result<OutFile, FileError> {
        let path = path.as_ref().to_path_buf();
        let f = std::fs::File::create(&path).map_err(|e| FileError::new(&path, e))?;
        Ok(OutFile {
            path,
            w: std::io::BufWriter::with_capacity(1 << 16, f),
        })
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `bytes`.
    pub fn put(&mut self, bytes: &[u8]) -> Result<(), FileError> {
        self.w
            .write_all(bytes)
            .map_err(|e| FileError::new(&self.path, e))
    }

    /// Flushes and closes the file; its path.
    pub fn finish(mut self) -> Result<PathBuf, FileError> {
        self.w.flush().map_err(|e| FileError::new(&self.path, e))?;
        Ok(self.path)
    }

    /// The buffered writer, for encoders that take one (MCAP).
    pub fn writer(&mut self) -> &mut std::io::BufWriter<std::fs::File> {
        &mut self.w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-dir").join("x.csv");
        let e = OutFile::create(&missing).err().unwrap().to_string();
        assert!(
            e.contains("no-such-dir/x.csv") && e.contains("writable"),
            "{e}"
        );
        let mut f = OutFile::create(dir.path().join("a.txt")).unwrap();
        f.put(b"abc").unwrap();
        let p = f.finish().unwrap();
        assert_eq!(std::fs::read_to_string(p).unwrap(), "abc");
    }

    #[test]
    fn a_read_error_says_read_and_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("absent.mcap");
        let source = std::fs::File::open(&missing).err().unwrap();
        let e = FileError::read(&missing, source).to_string();
        assert!(
            e.starts_with("cannot read ") && e.contains("absent.mcap") && !e.contains("writable"),
            "{e}"
        );
    }
}
