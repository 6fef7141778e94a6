//! Atomic file output: write to a temporary file beside the target, fsync, rename over it.
//!
//! Until [`AtomicFile::commit`] the target is untouched; dropping an uncommitted file removes the
//! temporary. After a crash at any point the target holds either its old contents or the new ones.
//!
//! A command with several outputs commits them together with [`commit_all`]: every file is
//! written and synced before the first one is renamed into place, and on any failure before that
//! none appears and every temporary is removed. Errors name the path asked for, never the
//! temporary.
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
        let file = File::create(&temp).map_err(|e| with_path(&target, e))?;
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

    /// Flushes and fsyncs what was written, without putting it in place yet.
    fn sync(&mut self) -> io::Result<()> {
        let writer = self
            .writer
            .as_mut()
            .expect("an uncommitted file has its writer");
        writer.flush().map_err(|e| with_path(&self.target, e))?;
        if self.temp.is_some() {
            writer
                .get_ref()
                .sync_all()
                .map_err(|e| with_path(&self.target, e))?;
        }
        Ok(())
    }

    /// Renames the synced temporary over the target, then fsyncs its directory.
    fn put_in_place(mut self) -> io::Result<()> {
        drop(self.writer.take());
        let Some(temp) = self.temp.take() else {
            return Ok(());
        };
        if let Err(e) = fs::rename(&temp, &self.target) {
            let _ = fs::remove_file(&temp);
            return Err(with_path(&self.target, e));
        }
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

    /// Flushes, fsyncs and renames the file into place, then fsyncs its directory.
    pub fn commit(mut self) -> io::Result<()> {
        self.sync()?;
        self.put_in_place()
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
        self.writer
            .as_mut()
            .expect("an uncommitted file has its writer")
            .write(buf)
            .map_err(|e| with_path(&self.target, e))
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
        drop(self.writer.take());
        if let Some(temp) = self.temp.take() {
            let _ = fs::remove_file(temp);
        }
    }
}

/// Commits several files together: all are flushed and synced first, and only when every one
/// is ready are they renamed into place, in order. A failure before the renames leaves every
/// target untouched and removes every temporary.
pub fn commit_all(files: Vec<AtomicFile>) -> io::Result<()> {
    let mut files = files;
    for f in &mut files {
        f.sync()?;
    }
    for f in files {
        f.put_in_place()?;
    }
    Ok(())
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
    #[cfg(target_os = "linux")]
    fn an_unwritable_directory_names_the_path_asked_for() {
        let err = AtomicFile::create("/proc/p.json").unwrap_err().to_string();
        assert!(err.starts_with("/proc/p.json: "), "{err}");
        assert!(!err.contains(".tmp"), "{err}");
    }

    #[test]
    fn commit_all_puts_every_file_in_place_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.json"));
        let mut fa = AtomicFile::create(&a).unwrap();
        fa.write_all(b"a").unwrap();
        let mut fb = AtomicFile::create(&b).unwrap();
        fb.write_all(b"b").unwrap();
        commit_all(vec![fa, fb]).unwrap();
        assert_eq!(fs::read(&a).unwrap(), b"a");
        assert_eq!(fs::read(&b).unwrap(), b"b");
        assert_eq!(entries(dir.path()), ["a.csv", "b.json"]);
        // The second output cannot be created: the first, already written, never appears.
        let c = dir.path().join("c.csv");
        let mut fc = AtomicFile::create(&c).unwrap();
        fc.write_all(b"c").unwrap();
        let missing = dir.path().join("no/such/dir/d.json");
        let err = AtomicFile::create(&missing).unwrap_err();
        assert!(err.to_string().contains("no/such/dir/d.json"), "{err}");
        drop(fc);
        assert_eq!(entries(dir.path()), ["a.csv", "b.json"]);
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
