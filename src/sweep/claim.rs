//! Run claims: two processes never run the same run at once, on one machine or on nodes
//! that share the output file system.
//!
//! Before a run starts, its process creates `trial-<k>.claim` beside the record with an
//! exclusive create (`O_EXCL`), which exactly one creator wins. The holder refreshes the
//! claim's modification time every [`HEARTBEAT`] while the run goes on and removes it
//! when the run ends. A claim whose time is older than [`STALE_AFTER`] belongs to a holder
//! that died (SIGKILL, a lost node) and may be taken over, by one taker at a time; so may
//! one whose holder was a process of this host that is no longer running.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How often a holder refreshes its claims.
pub(crate) const HEARTBEAT: Duration = Duration::from_secs(10);
/// How long a claim may go unrefreshed before it counts as abandoned.
pub(crate) const STALE_AFTER: Duration = Duration::from_secs(60);

/// What an attempt to claim a run found.
#[derive(Debug)]
pub(crate) enum ClaimOutcome {
    /// This process now holds the run.
    Claimed(Claim),
    /// Another holder has it: `holder` says who (the claim's or the takeover lock's
    /// holder line) or, for a file with no holder in it, which file and how old it is.
    /// `named`: the file names its holder (a process that heartbeats, or is alive on
    /// this host); `false` for a file with no holder written, which is judged by its age
    /// alone (a crash between creating and writing it), so nobody may be running the run.
    HeldElsewhere { holder: String, named: bool },
}

/// A held claim; dropping it releases the run.
#[derive(Debug)]
pub(crate) struct Claim {
    path: PathBuf,
}

impl Claim {
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Marks the holder alive.
    pub(crate) fn refresh(&self) {
        if let Ok(f) = OpenOptions::new().write(true).open(&self.path) {
            let _ = f.set_modified(SystemTime::now());
        }
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Who this process is, as a claim file states it.
fn holder_line() -> String {
    let host =
        fs::read_to_string("/etc/hostname").map(|h| h.trim().to_string()).unwrap_or_default();
    format!("pid={} host={}\n", std::process::id(), if host.is_empty() { "?" } else { &host })
}

/// Whether the claim's holder is a process of this host that no longer runs (a sweep
/// killed with SIGKILL): then the claim is abandoned at once, not after [`STALE_AFTER`].
fn holder_is_gone(path: &Path) -> bool {
    let Ok(text) = fs::read_to_string(path) else { return false };
    let field =
        |key: &str| text.split_whitespace().find_map(|kv| kv.strip_prefix(key)).map(str::to_string);
    let (Some(pid), Some(host)) = (field("pid="), field("host=")) else { return false };
    let this_host = holder_line();
    let same_host = this_host.split_whitespace().any(|kv| kv == format!("host={host}"));
    same_host
        && pid.parse::<u32>().is_ok()
        && Path::new("/proc/self").exists()
        && !Path::new("/proc").join(&pid).exists()
}

fn is_stale(path: &Path, stale_after: Duration) -> bool {
    if holder_is_gone(path) {
        return true;
    }
    let Ok(meta) = fs::metadata(path) else { return false };
    let Ok(modified) = meta.modified() else { return false };
    SystemTime::now().duration_since(modified).is_ok_and(|age| age > stale_after)
}

/// How long a holder takes between creating its claim or lock and writing its line
/// into it, at most: a file found empty is read again after this before it counts as
/// naming no holder.
const WRITE_GRACE: Duration = Duration::from_millis(100);

/// Who holds the claim or lock at `path`: its holder line, or, when it has none (even
/// after [`WRITE_GRACE`]), the file, its age and when it counts as abandoned. The flag
/// says whether the file names a holder.
fn holder_of(path: &Path, what: &str, stale_after: Duration) -> (String, bool) {
    let read = || fs::read_to_string(path).unwrap_or_default().trim().to_string();
    let mut text = read();
    if text.is_empty() {
        std::thread::sleep(WRITE_GRACE);
        text = read();
    }
    let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    if text.is_empty() && !path.exists() {
        // Removed while we looked: a live holder has just moved on (took the run, or
        // finished it).
        return (format!("{what} {name}, released meanwhile"), true);
    }
    if text.split_whitespace().any(|kv| kv.starts_with("pid=")) {
        let text = if what == "claim" { text } else { format!("{what}: {text}") };
        return (text, true);
    }
    let age = fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .map_or_else(|| "of unknown age".to_string(), |a| format!("{}s old", a.as_secs()));
    let content = if text.is_empty() { "no holder written" } else { "no holder line" };
    (
        format!(
            "{what} {name} with {content}, {age}; abandoned once {}s old",
            stale_after.as_secs()
        ),
        false,
    )
}

/// Tries to claim the run whose claim file is `path` (its directory must exist).
pub(crate) fn try_claim(path: &Path) -> std::io::Result<ClaimOutcome> {
    try_claim_with(path, STALE_AFTER)
}

/// [`try_claim`] with another staleness limit (tests).
pub(crate) fn try_claim_with(path: &Path, stale_after: Duration) -> std::io::Result<ClaimOutcome> {
    let held = |file: &Path, what: &str| {
        let (holder, named) = holder_of(file, what, stale_after);
        Ok(ClaimOutcome::HeldElsewhere { holder, named })
    };
    match create_claim(path)? {
        Some(claim) => return Ok(ClaimOutcome::Claimed(claim)),
        None if !is_stale(path, stale_after) => return held(path, "claim"),
        None => {}
    }
    // Abandoned. Only the process holding `<claim>.takeover` may remove it, and it looks
    // again under that lock, so a claim made meanwhile by another taker is never removed.
    let mut lock = path.as_os_str().to_owned();
    lock.push(".takeover");
    let lock = PathBuf::from(lock);
    match create_takeover_lock(&lock, stale_after)? {
        true => {
            let outcome = (|| {
                if is_stale(path, stale_after) {
                    let _ = fs::remove_file(path);
                }
                match create_claim(path)? {
                    Some(claim) => Ok(ClaimOutcome::Claimed(claim)),
                    None => held(path, "claim"),
                }
            })();
            let _ = fs::remove_file(&lock);
            outcome
        }
        // A taker that is not known to be gone holds the lock: the run is its (the
        // lock, not the abandoned claim, says who).
        false => held(&lock, "takeover lock"),
    }
}

/// Takes the takeover lock `lock`, which states its holder as a claim does; a lock left by
/// a taker that died (its process gone, or unrefreshed past `stale_after`) is removed and
/// taken. `false`: a live taker holds it.
fn create_takeover_lock(lock: &Path, stale_after: Duration) -> std::io::Result<bool> {
    for _ in 0..2 {
        match OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                f.write_all(holder_line().as_bytes())?;
                return Ok(true);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                if !is_stale(lock, stale_after) {
                    return Ok(false);
                }
                let _ = fs::remove_file(lock);
            }
            Err(e) => return Err(e),
        }
    }
    Ok(false)
}

/// Runs `work` holding the claim at `path` (its directory is created), refreshing it
/// every [`HEARTBEAT`] until `work` returns: what `mctspo run` does, so a `run` and a
/// sweep (or two `run`s) of one run never write its files at once. `Err(holder)` when a
/// live holder has the run.
pub(crate) fn run_claimed<T>(
    path: &Path,
    work: impl FnOnce() -> T,
) -> std::io::Result<Result<T, String>> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir)?;
    }
    let claim = match try_claim(path)? {
        ClaimOutcome::Claimed(c) => c,
        ClaimOutcome::HeldElsewhere { holder, .. } => return Ok(Err(holder)),
    };
    let (done, wait) = std::sync::mpsc::channel::<()>();
    let result = std::thread::scope(|s| {
        let claim = &claim;
        s.spawn(move || {
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(HEARTBEAT)
            {
                claim.refresh();
            }
        });
        let result = work();
        drop(done);
        result
    });
    drop(claim);
    Ok(Ok(result))
}

/// A claim held for as long as the value lives, refreshed every [`HEARTBEAT`] by a
/// thread of its own: what a run driven from outside (a Python trial, call by call)
/// holds, where [`run_claimed`] holds one for the length of a closure.
#[derive(Debug)]
pub(crate) struct HeldClaim {
    claim: Option<Claim>,
    stop: Option<std::sync::mpsc::Sender<()>>,
    beat: Option<std::thread::JoinHandle<()>>,
}

impl HeldClaim {
    /// Claims the run at `path` (its directory is created) and starts its heartbeat;
    /// `Err(holder)` when a live holder has it (a dead one's claim is taken over, as
    /// [`try_claim`] takes it over).
    pub(crate) fn take(path: &Path) -> std::io::Result<Result<HeldClaim, String>> {
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir)?;
        }
        let claim = match try_claim(path)? {
            ClaimOutcome::Claimed(c) => c,
            ClaimOutcome::HeldElsewhere { holder, .. } => return Ok(Err(holder)),
        };
        let (stop, wait) = std::sync::mpsc::channel::<()>();
        let file = claim.path.clone();
        let beat = std::thread::Builder::new().name("mctspo-claim".into()).spawn(move || {
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(HEARTBEAT)
            {
                if let Ok(f) = OpenOptions::new().write(true).open(&file) {
                    let _ = f.set_modified(SystemTime::now());
                }
            }
        })?;
        Ok(Ok(HeldClaim { claim: Some(claim), stop: Some(stop), beat: Some(beat) }))
    }

    #[cfg(test)]
    pub(crate) fn path(&self) -> &Path {
        self.claim.as_ref().map_or(Path::new(""), |c| c.path())
    }
}

impl Drop for HeldClaim {
    /// Stops the heartbeat, then removes the claim.
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(beat) = self.beat.take() {
            let _ = beat.join();
        }
        drop(self.claim.take());
    }
}

/// Creates the claim file exclusively; `None` when it exists.
fn create_claim(path: &Path) -> std::io::Result<Option<Claim>> {
    match OpenOptions::new().write(true).create_new(true).open(path) {
        Ok(mut f) => {
            f.write_all(holder_line().as_bytes())?;
            Ok(Some(Claim { path: path.to_path_buf() }))
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(None),
        Err(e) => Err(e),
    }
}

/// Keeps the claims a process holds alive: every [`HEARTBEAT`], each registered claim
/// file gets a fresh modification time.
#[derive(Default)]
pub(crate) struct Heartbeat {
    held: std::sync::Mutex<Vec<PathBuf>>,
}

impl Heartbeat {
    pub(crate) fn hold(&self, claim: &Claim) {
        self.held.lock().expect("heartbeat lock").push(claim.path.clone());
    }
    pub(crate) fn release(&self, claim: &Claim) {
        self.held.lock().expect("heartbeat lock").retain(|p| p != &claim.path);
    }
    /// Refreshes every held claim once.
    pub(crate) fn beat(&self) {
        for p in self.held.lock().expect("heartbeat lock").iter() {
            if let Ok(f) = File::options().write(true).open(p) {
                let _ = f.set_modified(SystemTime::now());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_claimant_wins_and_release_frees_the_run() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-0.claim");
        let ClaimOutcome::Claimed(c) = try_claim(&p).unwrap() else { panic!("first claim") };
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::HeldElsewhere { .. }));
        drop(c);
        assert!(!p.exists());
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::Claimed(_)));
    }

    #[test]
    fn an_abandoned_claim_is_taken_over_by_exactly_one() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-0.claim");
        fs::write(&p, "pid=1 host=gone\n").unwrap();
        let old = SystemTime::now() - Duration::from_secs(3600);
        File::options().write(true).open(&p).unwrap().set_modified(old).unwrap();
        let winners = std::thread::scope(|s| {
            let hs: Vec<_> = (0..8).map(|_| s.spawn(|| try_claim(&p).unwrap())).collect();
            let outcomes: Vec<ClaimOutcome> = hs.into_iter().map(|h| h.join().unwrap()).collect();
            outcomes.iter().filter(|o| matches!(o, ClaimOutcome::Claimed(_))).count()
        });
        assert_eq!(winners, 1);
    }

    /// The pid of a process of this machine that has exited, and this machine's host name
    /// as a claim states it.
    fn dead_local_holder() -> (u32, String) {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let host = holder_line().split_whitespace().nth(1).unwrap().to_string();
        (dead, host)
    }

    #[test]
    fn a_claim_of_a_dead_local_process_is_abandoned_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-0.claim");
        let (dead, host) = dead_local_holder();
        fs::write(&p, format!("pid={dead} {host}\n")).unwrap();
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::Claimed(_)));
        // A live local holder keeps it.
        fs::write(&p, format!("pid={} {host}\n", std::process::id())).unwrap();
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::HeldElsewhere { .. }));
    }

    #[test]
    fn a_dead_takers_lock_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-1.claim");
        let (dead, host) = dead_local_holder();
        // Both the claim and the takeover lock belong to a process that is gone, and both
        // are fresh: the run is still taken at once.
        fs::write(&p, format!("pid={dead} {host}\n")).unwrap();
        fs::write(dir.path().join("trial-1.claim.takeover"), format!("pid={dead} {host}\n"))
            .unwrap();
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::Claimed(_)));
        assert!(!dir.path().join("trial-1.claim.takeover").exists());
    }

    #[test]
    fn an_empty_takeover_lock_is_judged_by_its_age_and_names_itself() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-2.claim");
        let lock = dir.path().join("trial-2.claim.takeover");
        let (dead, host) = dead_local_holder();
        // What a taker that crashed between creating and writing its lock leaves.
        fs::write(&p, format!("pid={dead} {host}\n")).unwrap();
        fs::write(&lock, "").unwrap();
        let ClaimOutcome::HeldElsewhere { holder, named } = try_claim(&p).unwrap() else {
            panic!("a fresh lock is held")
        };
        assert!(!named, "{holder}");
        assert!(!holder.contains(&format!("pid={dead}")), "not the dead claimant: {holder}");
        assert!(
            holder.starts_with("takeover lock trial-2.claim.takeover with no holder written, ")
                && holder.ends_with("; abandoned once 60s old"),
            "{holder}"
        );
        // Old enough, it is abandoned like any other stale lock.
        let old = SystemTime::now() - Duration::from_secs(3600);
        File::options().write(true).open(&lock).unwrap().set_modified(old).unwrap();
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::Claimed(_)));
        assert!(!lock.exists());
        // A live taker's lock names it.
        fs::write(&p, format!("pid={dead} {host}\n")).unwrap();
        fs::write(&lock, format!("pid={} {host}\n", std::process::id())).unwrap();
        let ClaimOutcome::HeldElsewhere { holder, named } = try_claim(&p).unwrap() else {
            panic!("a live taker holds it")
        };
        assert!(named && holder.starts_with("takeover lock: pid="), "{holder}");
    }

    #[test]
    fn run_claimed_holds_the_run_while_it_works() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("acrobot/x/trial-0.claim");
        let inner = run_claimed(&p, || {
            assert!(p.exists());
            run_claimed(&p, || ()).unwrap()
        })
        .unwrap()
        .unwrap();
        let holder = inner.unwrap_err();
        assert!(holder.contains(&format!("pid={}", std::process::id())), "{holder}");
        assert!(!p.exists(), "released after the work");
    }

    #[test]
    fn a_refreshed_claim_stays_held() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trial-0.claim");
        let ClaimOutcome::Claimed(c) = try_claim(&p).unwrap() else { panic!() };
        let old = SystemTime::now() - Duration::from_secs(3600);
        File::options().write(true).open(&p).unwrap().set_modified(old).unwrap();
        c.refresh();
        assert!(matches!(try_claim(&p).unwrap(), ClaimOutcome::HeldElsewhere { .. }));
    }
}
