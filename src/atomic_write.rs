//! Writing an output file so that a failure never leaves a complete-looking file
//! (docs/design.md §5): the content goes to a temporary sibling `NAME.<pid>-<n>.tmp`,
//! unique to the writing process and call, and only a fully written and flushed file is
//! renamed over `NAME`. Two processes writing one file (two `run`s of one run, Slurm
//! tasks writing one plan) never write into, or rename away, each other's temporary: the
//! file ends as one writer's whole content.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// `NAME.tmp`: the temporary name of builds before 2026-12-22 (cleaned up, never written).
pub(crate) fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// A temporary sibling of `path` no other writer uses: `NAME.<pid>-<n>.tmp`.
pub(crate) fn unique_tmp_path(path: &Path) -> PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".{}-{n}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Removes the temporaries a killed writer of `path` may have left (`NAME.tmp`,
/// `NAME.<pid>-<n>.tmp`). Only for a caller that holds the file alone (a run's claim).
pub(crate) fn remove_stale_tmps(path: &Path) {
    let _ = fs::remove_file(tmp_path(path));
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else { return };
    let prefix = format!("{}.", name.to_string_lossy());
    let Ok(entries) = fs::read_dir(if dir.as_os_str().is_empty() { Path::new(".") } else { dir })
    else {
        return;
    };
    for e in entries.flatten() {
        let n = e.file_name();
        let n = n.to_string_lossy();
        if n.starts_with(&prefix) && n.ends_with(".tmp") {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// Runs `fill` on a buffered writer to a unique temporary sibling of `path`, then renames
/// it to `path`. On any error (from `fill`, the flush or the rename) the temporary file
/// is removed and `path` is left untouched.
pub fn write_atomically<T, E>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<io::Error>,
{
    write_atomically_via(&unique_tmp_path(path), path, fill)
}

/// [`write_atomically`] through a given temporary name (one unique to the writer when
/// several processes may write `path` at once).
pub(crate) fn write_atomically_via<T, E>(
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
pub(crate) fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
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
        // Nothing but the first file is left: no temporary of either write.
        let names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["out.csv"]);
    }

    #[test]
    fn temporaries_are_unique_per_call_and_stale_ones_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("trial-0.csv");
        let (a, b) = (unique_tmp_path(&out), unique_tmp_path(&out));
        assert_ne!(a, b);
        let pid = std::process::id().to_string();
        assert!(a.to_string_lossy().contains(&pid) && a.to_string_lossy().ends_with(".tmp"));
        for p in [&a, &b, &tmp_path(&out)] {
            fs::write(p, "half").unwrap();
        }
        // A sibling of another file stays.
        fs::write(dir.path().join("trial-1.csv.9-0.tmp"), "x").unwrap();
        remove_stale_tmps(&out);
        let names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["trial-1.csv.9-0.tmp"]);
    }
}
