//! Writing an output file so that a failure never leaves a complete-looking file
//! (docs/design.md §5): the content goes to `NAME.tmp` beside the target, and only a fully
//! written and flushed file is renamed over `NAME`.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary sibling `NAME.tmp` that [`write_atomically`] writes first.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Runs `fill` on a buffered writer to `path`'s `.tmp` sibling, then renames it to
/// `path`. On any error (from `fill`, the flush or the rename) the temporary file is
/// removed and `path` is left untouched.
pub fn write_atomically<T, E>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<io::Error>,
{
    write_atomically_via(&tmp_path(path), path, fill)
}

/// [`write_atomically`] through a given temporary name (one unique to the writer when
/// several processes may write `path` at once).
pub fn write_atomically_via<T, E>(
    tmp: &Path,
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<io::Error>,
{
    let result = (|| {
        let mut w = BufWriter::new(File::create(tmp)?);
        let value = fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(tmp, path)?;
        Ok(value)
    })();
    if result.is_err() {
        let _ = fs::remove_file(tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_renames_and_failure_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.csv");
        write_atomically(&out, |w| -> io::Result<()> { w.write_all(b"a,b\n") }).unwrap();
        assert_eq!(fs::read_to_string(&out).unwrap(), "a,b\n");
        assert!(!tmp_path(&out).exists());

        let other = dir.path().join("other.csv");
        let r = write_atomically(&other, |w| -> io::Result<()> {
            w.write_all(b"half")?;
            Err(io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert!(!other.exists());
        assert!(!tmp_path(&other).exists());
    }
}
