//! A saved [`EpisodeEnv`](crate::gym::episode::EpisodeEnv): what `get_state`, `set_state`, `copy.deepcopy` and `pickle`
//! carry. Restored, the episode goes on bit for bit as the original would, mid-episode
//! included.
//!
//! The bytes describe themselves, so a state of another task, another version or a cut
//! file is refused with what it is, never half-applied:
//!
//! ```text
//! magic "mctspo-env-state\n" | version u32 | label (u32 length, UTF-8: the task and
//! its parameters) | phase u8 | steps u64 | kind u8 (1 exact, 2 replay) | task bytes
//! (u64 count, then the bytes) | actions since the reset (u64 count, f64 each)
//! ```
//!
//! All numbers little-endian. `exact`: the task's own state (`Env::save_state`: the
//! classic tasks' variables; the robots' whole `mjData`, 120 to 390 KB, since `mj_step1`
//! rewrites `qpos` and no smaller part restores the same bits), valid for this build's
//! MuJoCo. `replay`: a task whose engine cannot be put back exactly (the walker's
//! Box2D world, whose contacts and solver caches are not reachable from outside) is reset
//! and stepped through the episode's actions again, which costs one step per step taken.

use thiserror::Error;

use crate::envs::EnvError;

pub(crate) const MAGIC: &[u8] = b"mctspo-env-state\n";
pub(crate) const VERSION: u32 = 1;

/// Why a saved state could not be restored.
#[derive(Debug, Error)]
pub enum StateError {
    /// The bytes are not a saved env state.
    #[error("not a saved mctspo env state (it does not start with the state's magic bytes)")]
    NotAState,
    /// A state of another format version.
    #[error("a saved env state of version {found}; this build reads version {VERSION}")]
    Version {
        /// What was found.
        found: u32,
    },
    /// A state of another task.
    #[error("a saved state of `{state}`, not of this env's `{env}`")]
    OtherTask {
        /// The state given.
        state: String,
        /// The task's name.
        env: String,
    },
    /// The bytes end before the state does.
    #[error("the saved state ends at byte {at}, inside its {field}: the bytes were cut")]
    Truncated {
        /// The field concerned.
        field: &'static str,
        /// The byte offset.
        at: usize,
    },
    /// Bytes after the state's end.
    #[error("the saved state has {extra} bytes after its end")]
    Trailing {
        /// Bytes left over.
        extra: usize,
    },
    /// A field with a value no state has.
    #[error("the saved state's {field} is {value}, which no state has")]
    Field {
        /// The field concerned.
        field: &'static str,
        /// The value given.
        value: u64,
    },
    /// Replaying the saved actions failed.
    #[error("replaying the saved episode, step {step}: {cause}")]
    Replay {
        /// The step number.
        step: usize,
        /// The underlying error.
        cause: String,
    },
    /// The task refused the restored state.
    #[error("restoring the saved state: {0}")]
    Task(#[from] EnvError),
}

/// How the task's state is carried.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The task's own state, stored exactly.
    Exact = 1,
    /// The episode's actions, replayed from the reset.
    Replay = 2,
}

/// A saved env, decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedEnv {
    pub(crate) label: String,
    /// 0 not reset, 1 in an episode, 2 the episode ended.
    pub(crate) phase: u8,
    pub(crate) steps: u64,
    /// How the task's state is carried.
    pub kind: Kind,
    pub(crate) task: Vec<u8>,
    /// The episode's actions so far, row after row.
    pub actions: Vec<f64>,
}

impl SavedEnv {
    pub(crate) fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + self.task.len() + 8 * self.actions.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.label.len() as u32).to_le_bytes());
        out.extend_from_slice(self.label.as_bytes());
        out.push(self.phase);
        out.extend_from_slice(&self.steps.to_le_bytes());
        out.push(self.kind as u8);
        out.extend_from_slice(&(self.task.len() as u64).to_le_bytes());
        out.extend_from_slice(&self.task);
        out.extend_from_slice(&(self.actions.len() as u64).to_le_bytes());
        for v in &self.actions {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Decodes a saved env.
    pub fn decode(bytes: &[u8]) -> Result<SavedEnv, StateError> {
        if !bytes.starts_with(MAGIC) {
            return Err(StateError::NotAState);
        }
        let mut r = Reader { bytes, at: MAGIC.len() };
        let version = u32::from_le_bytes(r.take("version")?);
        if version != VERSION {
            return Err(StateError::Version { found: version });
        }
        let len = u32::from_le_bytes(r.take("label length")?) as usize;
        let label = r.slice("label", len)?;
        let label = String::from_utf8(label.to_vec())
            .map_err(|_| StateError::Field { field: "label", value: len as u64 })?;
        let [phase] = r.take("phase")?;
        if phase > 2 {
            return Err(StateError::Field { field: "phase", value: phase.into() });
        }
        let steps = u64::from_le_bytes(r.take("step count")?);
        let kind = match r.take("kind")? {
            [1] => Kind::Exact,
            [2] => Kind::Replay,
            [k] => return Err(StateError::Field { field: "kind", value: k.into() }),
        };
        let n = u64::from_le_bytes(r.take("task state length")?);
        let task = r.slice("task state", usize::try_from(n).unwrap_or(usize::MAX))?.to_vec();
        let actions = r.floats("actions")?;
        if r.at != bytes.len() {
            return Err(StateError::Trailing { extra: bytes.len() - r.at });
        }
        Ok(SavedEnv { label, phase, steps, kind, task, actions })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn slice(&mut self, field: &'static str, n: usize) -> Result<&'a [u8], StateError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or(StateError::Truncated { field, at: self.bytes.len() })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn take<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], StateError> {
        Ok(self.slice(field, N)?.try_into().expect("N bytes"))
    }
    fn floats(&mut self, field: &'static str) -> Result<Vec<f64>, StateError> {
        let n = u64::from_le_bytes(self.take(field)?);
        // A count the remaining bytes cannot hold is a cut file, not a huge allocation.
        let room = (self.bytes.len() - self.at) / 8;
        if n > room as u64 {
            return Err(StateError::Truncated { field, at: self.bytes.len() });
        }
        let raw = self.slice(field, 8 * n as usize)?;
        Ok(raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8"))).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SavedEnv {
        SavedEnv {
            label: "hopper@target_x=2.5".into(),
            phase: 1,
            steps: 3,
            kind: Kind::Exact,
            task: vec![1, 2, 3, 250],
            actions: vec![1.0, -0.0, 0.3, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        }
    }

    #[test]
    fn a_state_round_trips_bit_for_bit() {
        let s = sample();
        let back = SavedEnv::decode(&s.encode()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.actions[1].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn every_truncation_and_every_bad_field_is_refused_by_name() {
        let bytes = sample().encode();
        for cut in 0..bytes.len() {
            let e = SavedEnv::decode(&bytes[..cut]).unwrap_err();
            if cut < MAGIC.len() {
                assert!(matches!(e, StateError::NotAState), "cut at {cut}: {e}");
            } else {
                assert!(matches!(e, StateError::Truncated { .. }), "cut at {cut}: {e}");
            }
        }
        let mut long = bytes.clone();
        long.push(0);
        assert!(matches!(SavedEnv::decode(&long), Err(StateError::Trailing { extra: 1 })));
        let mut v2 = bytes.clone();
        v2[MAGIC.len()] = 2;
        assert!(matches!(SavedEnv::decode(&v2), Err(StateError::Version { found: 2 })));
        let phase_at = MAGIC.len() + 4 + 4 + "hopper@target_x=2.5".len();
        let mut bad = bytes.clone();
        bad[phase_at] = 7;
        assert!(matches!(SavedEnv::decode(&bad), Err(StateError::Field { field: "phase", .. })));
        let mut bad = bytes;
        bad[phase_at + 9] = 3;
        assert!(matches!(SavedEnv::decode(&bad), Err(StateError::Field { field: "kind", .. })));
    }
}
