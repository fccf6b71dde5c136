//! Checkpoints: `trial-<k>.ckpt` beside a run's record, so a killed or preempted run goes
//! on where it was instead of starting again (docs/design.md §5 "Checkpoints").
//!
//! A run writes its checkpoint at a point between two steps of its search (an MCTSPO
//! iteration, a Deep GA wave of evaluations, a TRPO iteration) once `--checkpoint-every`
//! seconds have passed since the last one, and at the next such point after SIGTERM or
//! SIGINT (`crate::stop::request_stop`), after which it stops with [`crate::run::RunError::Stopped`].
//! The state saved is everything the rest of the run reads, so a resumed run ends with
//! the bytes an uninterrupted one writes (wall times aside).
//!
//! File layout (all integers little-endian):
//! `MCTSPOCK` | format u32 | build id (u32 length, UTF-8) | settings hash (32 bytes) |
//! payload length u64 | SHA-256 of the payload (32 bytes) | payload (postcard).
//! The build id is the crate version and git commit: another build may compute other
//! floats, so its checkpoint is refused. The settings hash covers everything that
//! decides the run's numbers (env, params, model bytes, algorithm settings, seed, budget,
//! count, noise source, forward kernel), and nothing run-level (`--threads`, `--jobs`,
//! `--out`, `--checkpoint-every`). A refused, truncated or corrupted file is reported in
//! one line and the run starts from zero.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::run::recorder::{Progress, RecordWriteError, write_atomic};
use crate::stop::stop_requested;

const MAGIC: &[u8; 8] = b"MCTSPOCK";
/// Bumped whenever any saved state changes shape.
pub(crate) const FORMAT: u32 = 4;
/// Why a text or a number is no checkpoint period (`--checkpoint-every`,
/// `checkpoint_every=`), in one message for every front end.
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
#[error("expected seconds between checkpoints: a number from 0 (off) to 1e9")]
pub struct CheckpointEveryError;

/// `--checkpoint-every S`: seconds (fractions allowed) from 0 (off) to 1e9.
pub fn parse_every(s: &str) -> Result<f64, CheckpointEveryError> {
    s.trim().parse::<f64>().map_err(|_| CheckpointEveryError).and_then(check_every)
}

/// Seconds between checkpoints as a number, checked as `parse_every` checks text.
pub fn check_every(v: f64) -> Result<f64, CheckpointEveryError> {
    if v.is_finite() && (0.0..=1e9).contains(&v) { Ok(v) } else { Err(CheckpointEveryError) }
}

/// The checkpoint period of `--checkpoint-every S`: `None` for 0.
pub fn period(seconds: f64) -> Option<Duration> {
    (seconds > 0.0).then(|| Duration::from_secs_f64(seconds))
}

/// This build's identity as checkpoints state it.
pub(crate) fn build_id() -> String {
    format!(
        "mctspo {} {}",
        env!("CARGO_PKG_VERSION"),
        option_env!("MCTSPO_GIT_COMMIT").unwrap_or("unknown")
    )
}

/// Why a checkpoint file was not used.
#[derive(Debug, Error, PartialEq, Eq)]
pub(crate) enum Refused {
    #[error("not a checkpoint file")]
    NotACheckpoint,
    #[error("checkpoint format {found}, this build reads {FORMAT}")]
    OtherFormat { found: u32 },
    #[error("written by another build ({found}; this is {this})")]
    OtherBuild { found: String, this: String },
    #[error(
        "written for other settings (env, params, model, algorithm settings, seed, budget, count, noise or kernel differ)"
    )]
    OtherSettings,
    #[error("truncated ({have} of {want} bytes)")]
    Truncated { have: u64, want: u64 },
    #[error("corrupted (checksum mismatch)")]
    Corrupted,
    #[error("unreadable state: {0}")]
    Undecodable(String),
}

/// Why a checkpoint could not be written.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// The checkpoint file could not be written.
    #[error(transparent)]
    Write(#[from] RecordWriteError),
    /// The search state could not be encoded for the checkpoint of `path`.
    #[error("cannot encode the checkpoint of {path}: {message}")]
    Encode {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The checkpoint file of one run, and when it is due.
#[derive(Debug)]
pub struct Checkpointer {
    path: PathBuf,
    settings_hash: [u8; 32],
    /// `None`: checkpoints are off (`--checkpoint-every 0`).
    every: Option<Duration>,
    last: Instant,
    /// Bytes and seconds of the last write (for `bench` and the record).
    pub(crate) last_bytes: usize,
    pub(crate) last_write_s: f64,
}

impl Checkpointer {
    /// `every = None` turns checkpoints off; a stop request then ends the run without
    /// one.
    pub fn new(path: PathBuf, settings_hash: [u8; 32], every: Option<Duration>) -> Self {
        Checkpointer {
            path,
            settings_hash,
            every,
            last: Instant::now(),
            last_bytes: 0,
            last_write_s: 0.0,
        }
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
    pub(crate) fn enabled(&self) -> bool {
        self.every.is_some()
    }

    /// Whether the run should write a checkpoint now: its period has passed, or a stop
    /// was requested. Always false when checkpoints are off.
    pub(crate) fn due(&self) -> bool {
        match self.every {
            Some(every) => stop_requested() || self.last.elapsed() >= every,
            None => false,
        }
    }

    /// Writes `state` atomically and restarts the period.
    pub(crate) fn save<T: Serialize>(&mut self, state: &T) -> Result<(), CheckpointError> {
        let t0 = Instant::now();
        let bytes = encode(&build_id(), &self.settings_hash, state)
            .map_err(|message| CheckpointError::Encode { path: self.path.clone(), message })?;
        write_atomic(&self.path, &bytes)?;
        self.last = Instant::now();
        self.last_bytes = bytes.len();
        self.last_write_s = t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The saved state, if a usable checkpoint is there. A file that cannot be used is
    /// reported through `progress` in one line, and `None` returned: the run starts from
    /// zero (and overwrites it at its first checkpoint).
    pub(crate) fn load<T: DeserializeOwned>(&self, progress: &dyn Progress) -> Option<T> {
        let bytes = match std::fs::read(&self.path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
            Err(e) => {
                progress.on_note(&format!(
                    "warning: cannot read checkpoint {}: {e}; starting from zero",
                    self.path.display()
                ));
                return None;
            }
        };
        match decode(&bytes, &build_id(), &self.settings_hash) {
            Ok(state) => Some(state),
            Err(why) => {
                progress.on_note(&format!(
                    "warning: checkpoint {} not used: {why}; starting from zero",
                    self.path.display()
                ));
                None
            }
        }
    }

    /// Deletes the checkpoint (the run is complete), and the temporary file a write
    /// killed midway may have left.
    pub(crate) fn remove(&self) {
        let _ = std::fs::remove_file(&self.path);
        crate::atomic_write::remove_stale_tmps(&self.path);
    }
}

/// The file's bytes for `state`.
pub(crate) fn encode<T: Serialize>(
    build: &str,
    settings_hash: &[u8; 32],
    state: &T,
) -> Result<Vec<u8>, String> {
    let payload = postcard::to_allocvec(state).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(payload.len() + 128);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(build.len() as u32).to_le_bytes());
    out.extend_from_slice(build.as_bytes());
    out.extend_from_slice(settings_hash);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&Sha256::digest(&payload));
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Reads the header fields in order, telling a short file from a wrong one.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Refused> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or(
            Refused::Truncated { have: self.bytes.len() as u64, want: (self.at + n) as u64 },
        )?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, Refused> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")))
    }
    fn u64(&mut self) -> Result<u64, Refused> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
}

/// The state in `bytes`, if they are a whole checkpoint of this build and these settings.
pub(crate) fn decode<T: DeserializeOwned>(
    bytes: &[u8],
    build: &str,
    settings_hash: &[u8; 32],
) -> Result<T, Refused> {
    if bytes.len() < MAGIC.len() {
        return Err(if MAGIC.starts_with(bytes) {
            Refused::Truncated { have: bytes.len() as u64, want: MAGIC.len() as u64 }
        } else {
            Refused::NotACheckpoint
        });
    }
    let mut r = Reader { bytes, at: 0 };
    if r.take(MAGIC.len())? != MAGIC {
        return Err(Refused::NotACheckpoint);
    }
    let format = r.u32()?;
    if format != FORMAT {
        return Err(Refused::OtherFormat { found: format });
    }
    let build_len = r.u32()? as usize;
    if build_len > 4096 {
        return Err(Refused::Corrupted);
    }
    let found = String::from_utf8_lossy(r.take(build_len)?).into_owned();
    if found != build {
        return Err(Refused::OtherBuild { found, this: build.to_string() });
    }
    let hash = r.take(32)?;
    let payload_len = r.u64()?;
    let sum = r.take(32)?;
    let have = (bytes.len() - r.at) as u64;
    if have < payload_len {
        return Err(Refused::Truncated {
            have: bytes.len() as u64,
            want: r.at as u64 + payload_len,
        });
    }
    if have > payload_len {
        return Err(Refused::Corrupted);
    }
    let payload = &bytes[r.at..];
    if Sha256::digest(payload).as_slice() != sum {
        return Err(Refused::Corrupted);
    }
    // The settings are compared after the checksum, so a damaged file is never
    // mistaken for one of other settings.
    if hash != settings_hash {
        return Err(Refused::OtherSettings);
    }
    postcard::from_bytes(payload).map_err(|e| Refused::Undecodable(e.to_string()))
}

/// The SHA-256 of everything that decides a run's numbers, fed in as labelled parts so
/// that no two different settings hash the same bytes.
#[derive(Default)]
pub(crate) struct SettingsHash(Sha256);

impl SettingsHash {
    pub(crate) fn part(&mut self, label: &str, bytes: &[u8]) -> &mut Self {
        self.0.update((label.len() as u64).to_le_bytes());
        self.0.update(label.as_bytes());
        self.0.update((bytes.len() as u64).to_le_bytes());
        self.0.update(bytes);
        self
    }
    pub(crate) fn finish(self) -> [u8; 32] {
        self.0.finalize().into()
    }
}

/// A ChaCha8 stream's exact position: its key, stream and word position restore it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct RngState {
    seed: [u8; 32],
    stream: u64,
    word_pos: u128,
}

impl RngState {
    pub(crate) fn of(rng: &ChaCha8Rng) -> Self {
        RngState { seed: rng.get_seed(), stream: rng.get_stream(), word_pos: rng.get_word_pos() }
    }
    pub(crate) fn restore(&self) -> ChaCha8Rng {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos);
        rng
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct State {
        a: Vec<f64>,
        b: u64,
        c: Option<String>,
    }

    fn state() -> State {
        State { a: vec![1.5, f64::NEG_INFINITY, -0.0, f64::NAN], b: 7, c: Some("x".into()) }
    }

    #[test]
    fn checkpoint_periods_are_seconds_from_zero_to_a_billion() {
        assert_eq!(parse_every("0"), Ok(0.0));
        assert_eq!(parse_every(" 0.25 "), Ok(0.25));
        assert_eq!(parse_every("1e9"), Ok(1e9));
        for bad in ["-1", "1.1e9", "inf", "NaN", "soon", ""] {
            assert_eq!(parse_every(bad), Err(CheckpointEveryError), "{bad}");
        }
        assert_eq!(check_every(f64::NAN), Err(CheckpointEveryError));
    }

    fn same(x: &State, y: &State) -> bool {
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        bits(&x.a) == bits(&y.a) && x.b == y.b && x.c == y.c
    }

    #[test]
    fn a_checkpoint_round_trips_bit_for_bit() {
        let h = [3u8; 32];
        let bytes = encode("b1", &h, &state()).unwrap();
        let back: State = decode(&bytes, "b1", &h).unwrap();
        assert!(same(&back, &state()));
    }

    #[test]
    fn every_truncation_is_detected() {
        let h = [3u8; 32];
        let bytes = encode("b1", &h, &state()).unwrap();
        for n in 0..bytes.len() {
            let r = decode::<State>(&bytes[..n], "b1", &h);
            assert!(matches!(r, Err(Refused::Truncated { .. })), "cut at {n}: {r:?}");
        }
    }

    #[test]
    fn every_flipped_byte_is_refused() {
        let h = [3u8; 32];
        let bytes = encode("b1", &h, &state()).unwrap();
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x20;
            assert!(decode::<State>(&b, "b1", &h).is_err(), "byte {i} flipped was accepted");
        }
    }

    #[test]
    fn another_build_or_other_settings_are_refused() {
        let h = [3u8; 32];
        let bytes = encode("b1", &h, &state()).unwrap();
        assert!(matches!(decode::<State>(&bytes, "b2", &h), Err(Refused::OtherBuild { .. })));
        assert_eq!(decode::<State>(&bytes, "b1", &[4u8; 32]).unwrap_err(), Refused::OtherSettings);
        assert_eq!(decode::<State>(b"hello world", "b1", &h).unwrap_err(), Refused::NotACheckpoint);
    }

    #[test]
    fn a_checkpoint_of_an_older_format_is_refused_by_its_format() {
        // Format 2 stored MCTSPO's candidates with their magnitudes; format 3 stores
        // their seeds only (issue 37). The format is read before anything it shapes.
        let h = [3u8; 32];
        let mut bytes = encode("b1", &h, &state()).unwrap();
        bytes[MAGIC.len()..MAGIC.len() + 4].copy_from_slice(&(FORMAT - 1).to_le_bytes());
        assert_eq!(
            decode::<State>(&bytes, "b1", &h).unwrap_err(),
            Refused::OtherFormat { found: FORMAT - 1 }
        );
    }

    #[test]
    fn labelled_parts_do_not_run_together() {
        let mut a = SettingsHash::default();
        a.part("x", b"ab").part("y", b"c");
        let mut b = SettingsHash::default();
        b.part("x", b"a").part("y", b"bc");
        assert_ne!(a.finish(), b.finish());
    }

    #[test]
    fn a_restored_stream_continues_where_it_was() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        for _ in 0..13 {
            let _: u32 = rng.random();
        }
        let saved = RngState::of(&rng);
        let ahead: Vec<u32> = (0..100).map(|_| rng.random()).collect();
        let mut back = saved.restore();
        let again: Vec<u32> = (0..100).map(|_| back.random()).collect();
        assert_eq!(ahead, again);
    }
}
