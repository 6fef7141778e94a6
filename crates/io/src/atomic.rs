//! Atomic file output: write to a temporary file beside the target, fsync, rename over it.
//!
//! Until [`AtomicFile::commit`] the target is untouched; dropping an uncommitted file removes the
//! temporary. After a crash at any point the target holds either its old contents or the new ones.
//!
//! A target that exists and is not a regular file (`/dev/null`, `/dev/stdout`, a FIFO) cannot be
//! replaced and must not be: it is written to directly, and commit only flushes.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A file being written that appears at its path only when committed.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    /// The temporary file renamed over the target on commit; `None` when writing a device or
    /// FIFO directly.
    temp: Option<PathBuf>,
    writer: Option<BufWriter<File>>,
}

/// Distinguishes temporary files of one process.
static SEQUENCE: AtomicU64 = AtomicU64::new(0);

fn with_path(path: &Path, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

impl AtomicFile {
    /// Starts writing the file that will appear at `target`.
    pub fn create(target: impl AsRef<Path>) -> io::Result<Self> {
        let target = target.as_ref().to_path_buf();
        let name = target.file_name().ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{}: not a file path", target.display()),
            )
        })?;
        let special = fs::metadata(&target).is_ok_and(|m| !m.is_file() && !m.is_dir());
        if special {
            let file = fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| with_path(&target, e))?;
            return Ok(Self {
                target,
                temp: None,
                writer: Some(BufWriter::new(file)),
            });
        }
        let temp = target.with_file_name(format!(
            ".{}.tmp-{}-{}",
            name.to_string_lossy(),
            std::process::id(),
            SEQUENCE.fetch_add(1, Ordering::Relaxed)
        ));
        let file = File::create(&temp).map_err(|e| with_path(&temp, e))?;
        Ok(Self {
            target,
            temp: Some(temp),
            writer: Some(BufWriter::new(file)),
        })
    }

    /// The path the file appears at on commit.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, fsyncs and renames the file into place, then fsyncs its directory.
    pub fn commit(mut self) -> io::Result<()> {
        let writer = self
            .writer
            .take()
            .expect("an uncommitted file has its writer");
        let Some(temp) = self.temp.clone() else {
            return writer
                .into_inner()
                .map(drop)
                .map_err(|e| with_path(&self.target, e.into_error()));
        };
        let file = writer
            .into_inner()
            .map_err(|e| with_path(&temp, e.into_error()))?;
        file.sync_all().map_err(|e| with_path(&temp, e))?;
        drop(file);
        fs::rename(&temp, &self.target).map_err(|e| with_path(&self.target, e))?;
        let dir = match self.target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        // The rename is durable once the directory is; not every filesystem lets us open it.
        if let Ok(d) = File::open(&dir) {
            d.sync_all().map_err(|e| with_path(&dir, e))?;
        }
        Ok(())
    }

    /// Writes `bytes` to `target` atomically.
    pub fn write(target: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
        let mut f = Self::create(target)?;
        f.write_all(bytes)?;
        f.commit()
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let path = self.temp.as_deref().unwrap_or(&self.target);
        self.writer
            .as_mut()
            .expect("an uncommitted file has its writer")
            .write(buf)
            .map_err(|e| with_path(path, e))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer
            .as_mut()
            .expect("an uncommitted file has its writer")
            .flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some()
            && let Some(temp) = &self.temp
        {
            let _ = fs::remove_file(temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    #[cfg(unix)]
    fn a_device_is_written_to_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        let mut f = AtomicFile::create(null).unwrap();
        f.write_all(b"discarded").unwrap();
        f.commit().unwrap();
        assert!(fs::metadata(null).unwrap().file_type().is_char_device());
        AtomicFile::write(null, b"again").unwrap();
        assert!(fs::metadata(null).unwrap().file_type().is_char_device());
        assert!(fs::read_dir("/dev").unwrap().all(|e| {
            !e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".null.tmp")
        }));
    }

    #[test]
    fn nothing_appears_until_commit_and_nothing_remains_after_drop() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.json");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"half").unwrap();
        assert!(!target.exists());
        drop(f);
        assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
    }

    #[test]
    fn commit_replaces_the_old_contents_whole() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.json");
        fs::write(&target, b"old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"new contents").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"old");
        f.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"new contents");
        assert_eq!(entries(dir.path()), vec!["out.json".to_string()]);
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_path() {
        let err = AtomicFile::write("/nonexistent-dir-for-rhythm/x.json", b"x").unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent-dir-for-rhythm/"),
            "{err}"
        );
    }
}
