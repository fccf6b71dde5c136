//! A checkpoint whose payload is damaged but whose checksum was recomputed (a bug, a
//! tool, a hostile file) reaches the decoder and the algorithm's `check_resume`. For each
//! algorithm, single-byte changes of a real mid-run checkpoint's payload (every byte of
//! its first 64, then a stride over the rest) each resume to a finished run or start
//! from zero with a warning: never a panic, never a hang.

use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

use mctspo::algos::settings::RawSettings;
use mctspo::algos::{Algo, AlgoConfig};
use mctspo::envs::EnvConfig;
use mctspo::run::RunSpec;

use crate::support::run_support::{TestRun, run};
use mctspo::run::recorder::{Count, Progress};
use sha2::{Digest, Sha256};

/// Copies the run's checkpoint once the run is half way (checkpoints are written at every
/// safe point), and collects notes.
struct Grab<'a> {
    ckpt: &'a Path,
    copy: Mutex<Option<Vec<u8>>>,
    notes: Mutex<Vec<String>>,
}

impl Progress for Grab<'_> {
    fn on_episode(&self, env_steps: u64, budget: u64, _best: f64) {
        let mut copy = self.copy.lock().unwrap();
        if copy.is_none()
            && env_steps >= budget / 2
            && let Ok(bytes) = std::fs::read(self.ckpt)
        {
            *copy = Some(bytes);
        }
    }
    fn on_note(&self, line: &str) {
        self.notes.lock().unwrap().push(line.to_string());
    }
}

/// Where the payload starts: after the magic, the format, the build id, the settings hash,
/// the payload length and the payload's SHA-256.
fn payload_start(bytes: &[u8]) -> usize {
    let build_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    16 + build_len + 32 + 8 + 32
}

fn reseal(bytes: &mut [u8], start: usize) {
    let sum = Sha256::digest(&bytes[start..]);
    bytes[start - 32..start].copy_from_slice(&sum);
}

fn spec(env: &str, algo: &str, settings: &[(&str, &str)], steps: u64, out: &Path) -> TestRun {
    let env = EnvConfig::new(env, &[], None).unwrap();
    let algo = Algo::parse(algo).unwrap();
    let algo = AlgoConfig::new(algo, env.spec.family, &RawSettings::from_pairs(settings)).unwrap();
    let spec = RunSpec {
        env,
        steps,
        count: Count::Nominal,
        seed: 3,
        trial: 0,
        threads: 2,
        out: out.to_path_buf(),
        checkpoint_every: Some(Duration::from_nanos(1)),
    };
    TestRun { spec, algo }
}

fn fuzz(env: &str, algo: &str, settings: &[(&str, &str)], steps: u64) {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(env, algo, settings, steps, dir.path());
    let ckpt = spec.spec.location(&spec.algo).checkpoint_path(dir.path());
    let grab = Grab { ckpt: &ckpt, copy: Mutex::new(None), notes: Mutex::new(Vec::new()) };
    run(&spec, &grab).unwrap();
    let original = grab.copy.lock().unwrap().take().expect("a checkpoint half way");
    let start = payload_start(&original);
    let len = original.len() - start;
    assert!(len > 64, "{algo}: a payload of {len} bytes");
    let stride = (len / 60).max(1);
    // The resumed runs need not checkpoint again.
    let mut spec = spec;
    spec.spec.checkpoint_every = Some(Duration::from_secs(3600));
    let positions = (0..64).chain((64..len).step_by(stride));
    let (mut resumed, mut refused) = (0, 0);
    for p in positions {
        let mut bytes = original.clone();
        bytes[start + p] ^= 0xA5;
        reseal(&mut bytes, start);
        std::fs::write(&ckpt, &bytes).unwrap();
        grab.notes.lock().unwrap().clear();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&spec, &grab)));
        let Ok(result) = outcome else { panic!("{algo}: payload byte {p} made the run panic") };
        // A state that decodes and passes the checks is a state the search can go on
        // from; anything else starts from zero. Either way the run ends on its budget.
        let summary = result.unwrap_or_else(|e| panic!("{algo}: payload byte {p}: {e}"));
        assert!(summary.env_steps >= steps, "{algo}: byte {p} ended short");
        let notes = grab.notes.lock().unwrap();
        if notes.iter().any(|n| n.starts_with("resumed ")) {
            resumed += 1;
        } else {
            assert!(notes.iter().any(|n| n.ends_with("starting from zero")), "{algo}: {notes:?}");
            refused += 1;
        }
    }
    assert!(refused > 0, "{algo}: some damage is refused ({resumed} resumed)");
}

#[test]
fn mctspo_checkpoints_survive_damage() {
    fuzz("acrobot", "mctspo", &[], 3000);
}

#[test]
fn parallel_mctspo_checkpoints_survive_damage() {
    fuzz("acrobot", "mctspo", &[("parallel-leaves", "2")], 3000);
}

#[test]
fn deep_ga_checkpoints_survive_damage() {
    fuzz("acrobot", "deep-ga", &[("population", "20")], 4000);
}

#[test]
fn trpo_checkpoints_survive_damage() {
    fuzz("acrobot", "trpo", &[("batch", "500")], 3000);
}

#[test]
fn openai_es_checkpoints_survive_damage() {
    fuzz("acrobot", "openai-es", &[("pairs", "5")], 4000);
}

#[test]
fn novelty_search_checkpoints_survive_damage() {
    fuzz("acrobot", "novelty-search", &[("pairs", "5"), ("agents", "2")], 4000);
}
