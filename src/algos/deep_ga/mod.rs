//! Deep GA with safe mutation (the authors' `GATRD`; docs/algorithms.md §4,
//! docs/design.md §2): truncation selection with elites, every individual re-evaluated each
//! generation with one episode (`--episodes-per-eval` for more), children made by the
//! safe mutation on the parent's own episode of this generation.
//!
//! Individuals are seed chains; their parameters are carried from generation to
//! generation (child = parent + m d(seed), the policy fold's own step), so nothing
//! replays a chain. Evaluation and mutation run on the run's thread pool; items are
//! ordered by slot index and reach the recorder in that order, so the result does not
//! depend on the thread count.

pub(crate) mod bench;
pub(crate) mod config;

use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Map, json};

use std::path::Path;

use super::ReplayOutcome;
use super::algorithm::{Algorithm, Identity, Outcome, horizon_when_nominal};
use super::parallel::{Workers, items_certain_to_run};
use super::safe_mutation::{
    CandidateScratch, ParentBatch, PreparedParent, SafeMutationOutcome, candidate_magnitudes_into,
};
use super::settings::RawSettings;
use crate::algos::bench_error::BenchError;
use crate::envs::{EnvConfig, Family};
use crate::policy::{MlpActor, MlpShape, Mutation, build_policy, mutate_into};
use crate::rollout::{Episode, EpisodeRunner};
use crate::run::RunError;
use crate::run::RunSpec;
use crate::run::checkpoint_file::RngState;
use crate::run::driver::{Run, SafePoints};
use crate::run::record::RunRecord;
use crate::run::recorder::{BestPolicy, Count, Recorder};
pub(crate) use config::DeepGaConfig;

fn policy_err(e: crate::policy::PolicyError) -> RunError {
    RunError::Policy(e)
}

/// One thread's env, actor and safe-mutation buffers.
struct GaWorker {
    runner: EpisodeRunner,
    actor: MlpActor,
    prepared: PreparedParent,
    scratch: CandidateScratch,
    outcomes: Vec<SafeMutationOutcome>,
    rollout_time: Duration,
    mutation_time: Duration,
}

/// One episode's count for the recorder.
#[derive(Clone, Copy, Debug)]
struct EpisodeCount {
    steps: u64,
    ret: f64,
    reached_goal: bool,
    cut: Option<crate::rollout::Cut>,
}

impl GaWorker {
    fn new(env: &EnvConfig, shape: &MlpShape) -> Result<Self, RunError> {
        Ok(GaWorker {
            runner: EpisodeRunner::new(env)?,
            actor: MlpActor::zeros(shape.clone()),
            prepared: PreparedParent::new(),
            scratch: CandidateScratch::new(),
            outcomes: Vec::new(),
            rollout_time: Duration::ZERO,
            mutation_time: Duration::ZERO,
        })
    }

    /// `episodes` rollouts of `params`; the last one stays in `ep` as the parent batch.
    fn evaluate(
        &mut self,
        params: &[f32],
        episodes: usize,
        ep: &mut Episode,
    ) -> Result<Vec<EpisodeCount>, RunError> {
        let t0 = Instant::now();
        self.actor.set_params(params).map_err(policy_err)?;
        let mut counts = Vec::with_capacity(episodes);
        for _ in 0..episodes {
            let steps = self.runner.run(&mut self.actor, ep)?;
            counts.push(EpisodeCount {
                steps: steps as u64,
                ret: ep.ret,
                reached_goal: ep.reached_goal,
                cut: ep.cut,
            });
        }
        self.rollout_time += t0.elapsed();
        Ok(counts)
    }

    /// The safe-mutation magnitude of `seed` at `parent` on its episode.
    /// The safe-mutation outcome of each of `seeds` from one parent (its primal pass on
    /// its own episode computed once), each exactly what a call with that seed alone gives.
    fn magnitudes(
        &mut self,
        shape: &MlpShape,
        parent: &[f32],
        ep: &Episode,
        seeds: impl Iterator<Item = u32>,
        dmax: f64,
    ) -> Result<Vec<SafeMutationOutcome>, RunError> {
        let t0 = Instant::now();
        let batch = ParentBatch::from_episode(ep);
        self.prepared.prepare(shape, parent, &batch).map_err(policy_err)?;
        let mut made = Vec::new();
        for seed in seeds {
            self.outcomes.clear();
            candidate_magnitudes_into(
                shape,
                parent,
                &batch,
                &self.prepared,
                &[seed],
                dmax,
                &mut self.scratch,
                &mut self.outcomes,
            )
            .map_err(policy_err)?;
            made.push(self.outcomes[0]);
        }
        self.mutation_time += t0.elapsed();
        Ok(made)
    }
}

/// The parents of the next generation's slots: slots 0..T-1 take the top T in rank
/// order, later slots a parent drawn uniformly from the top T.
pub(crate) fn assign_parents(
    ranked: &[usize],
    population: usize,
    truncation: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<usize> {
    (0..population)
        .map(
            |slot| {
                if slot < truncation {
                    ranked[slot]
                } else {
                    ranked[rng.random_range(0..truncation)]
                }
            },
        )
        .collect()
}

/// The slots from `elites` on (the mutated ones) grouped by parent: one entry per distinct
/// parent in order of its first slot, with its slots in order.
pub(crate) fn children_by_parent(parents: &[usize], elites: usize) -> Vec<(usize, Vec<usize>)> {
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for (slot, &p) in parents.iter().enumerate().skip(elites) {
        match groups.iter_mut().find(|(q, _)| *q == p) {
            Some((_, slots)) => slots.push(slot),
            None => groups.push((p, vec![slot])),
        }
    }
    groups
}

/// Indices sorted by fitness, best first; equal fitness keeps the lower index first. A
/// NaN fitness (a broken episode) ranks after every number, so it is never selected as
/// a parent ahead of a real one.
pub fn rank(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| {
        let (fa, fb) = (fitness[a], fitness[b]);
        fa.is_nan().cmp(&fb.is_nan()).then(fb.total_cmp(&fa)).then(a.cmp(&b))
    });
    order
}

/// What a Deep GA run did besides its curve.
#[derive(Clone, Debug, Default)]
pub struct GaStats {
    pub(crate) generations: u64,
    pub(crate) mutations: u64,
    pub(crate) failed_mutations: u64,
    /// Individuals whose fitness was NaN (ranked last).
    pub(crate) nan_fitnesses: u64,
    /// Summed over workers: time in rollouts and in safe-mutation passes.
    pub(crate) rollout_time: Duration,
    pub(crate) mutation_time: Duration,
}

/// A Deep GA run's own part of a checkpoint, between two waves of evaluations: the
/// population's seed chains (their parameters are rebuilt from them), the fitnesses of
/// this generation's members evaluated so far, the selection stream and the counters.
/// The episodes of members evaluated before the checkpoint are not saved: the few that
/// become parents are run again, uncounted (the env and policy are deterministic), for
/// their safe mutations.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DeepGaState {
    chains: Vec<Vec<Mutation>>,
    fitness: Vec<f64>,
    /// Members `0..evaluated` of this generation have their fitness.
    evaluated: usize,
    rng: RngState,
    best_chain: Option<Vec<Mutation>>,
    generations: u64,
    mutations: u64,
    failed_mutations: u64,
    nan_fitnesses: u64,
}

/// The memory the kernel says a new allocation can have (`MemAvailable`), if it says.
fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// Members evaluated per wave and thread: the waves are the places a checkpoint can be
/// taken. (Waves never change a result: members reach the recorder in index order.)
const WAVE_PER_THREAD: usize = 16;

/// Deep GA in the registry (docs/algorithms.md §4).
pub struct DeepGaAlgorithm;

impl Algorithm for DeepGaAlgorithm {
    const NAME: &'static str = "deep-ga";
    const DISPLAY_NAME: &'static str = "Deep GA";
    const COLOUR: (u8, u8, u8) = (0, 128, 0);
    type Settings = DeepGaConfig;
    type State = DeepGaState;

    /// The authors' accounting: every evaluation episode is charged a horizon under
    /// `nominal`.
    fn charge(count: Count, horizon: u64) -> Option<u64> {
        horizon_when_nominal(count, horizon)
    }

    fn identity() -> Identity {
        Identity::shared_noise_table()
    }

    /// The paper's populations {100, 500, 1000}.
    fn table1_grid(_: Family) -> Vec<RawSettings> {
        ["100", "500", "1000"].map(|p| RawSettings::from_pairs(&[("population", p)])).to_vec()
    }

    fn quick_grid(_: Family) -> Vec<RawSettings> {
        vec![RawSettings::from_pairs(&[("population", "100")])]
    }

    /// One chain and one fitness per member, the evaluated prefix within the
    /// population, finite magnitudes.
    fn check_resume(_: &RunSpec, cfg: &DeepGaConfig, state: &DeepGaState) -> Result<(), String> {
        let pop = cfg.population;
        if state.chains.len() != pop || state.fitness.len() != pop || state.evaluated > pop {
            return Err(format!(
                "{} chains, {} fitnesses, {} evaluated for a population of {pop}",
                state.chains.len(),
                state.fitness.len(),
                state.evaluated
            ));
        }
        let finite = |c: &Vec<Mutation>| c.iter().all(|m| m.magnitude.is_finite());
        if !state.chains.iter().all(finite) || !state.best_chain.as_ref().is_none_or(finite) {
            return Err("a mutation of non-finite magnitude".into());
        }
        Ok(())
    }

    fn search(
        spec: &RunSpec,
        cfg: &DeepGaConfig,
        run: &mut Run<'_>,
        resume: Option<DeepGaState>,
    ) -> Result<Outcome, RunError> {
        let Run { recorder, points } = run;
        let (best_chain, stats) = evolve_observed(Evolution {
            env: &spec.env,
            cfg,
            seed: spec.seed,
            recorder,
            observe: &mut |_, _| {},
            resume,
            points: Some(points),
        })?;
        let best_policy = best_chain
            .as_ref()
            .map(|chain| BestPolicy::seed_chain(chain.iter().map(|m| (m.seed, m.magnitude)), None));
        let mut extra = Map::new();
        extra.insert("generations".into(), json!(stats.generations));
        extra.insert("safe_mutations".into(), json!(stats.mutations));
        extra.insert("safe_mutation_failures".into(), json!(stats.failed_mutations));
        extra.insert("nan_fitnesses".into(), json!(stats.nan_fitnesses));
        Ok(Outcome { best_policy, extra })
    }

    fn replay(
        record: &RunRecord,
        cfg: &DeepGaConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<ReplayOutcome, RunError> {
        super::replay::replay_seed_chain_record(record, env, path, cfg.hidden_activation)
    }

    fn best_actor(
        record: &RunRecord,
        cfg: &DeepGaConfig,
        env: &EnvConfig,
        path: &Path,
    ) -> Result<Box<dyn crate::rollout::Actor + Send>, RunError> {
        crate::algos::replay::seed_chain_actor(record, env, path, cfg.hidden_activation)
    }

    fn bench(env: &EnvConfig, seconds: f64, emit: &mut dyn FnMut(&str)) -> Result<(), BenchError> {
        emit(&bench::bench_deep_ga(env, seconds)?);
        Ok(())
    }
}

/// The GA loop proper, on the current rayon pool. Returns the best episode's chain.
pub(crate) fn evolve(
    env: &EnvConfig,
    cfg: &DeepGaConfig,
    seed: u32,
    recorder: &mut Recorder<'_>,
) -> Result<(Option<Vec<Mutation>>, GaStats), RunError> {
    let observe = &mut |_: &[Vec<Mutation>], _: &[f64]| {};
    evolve_observed(Evolution { env, cfg, seed, recorder, observe, resume: None, points: None })
}

/// Shown each fully evaluated generation: chains by slot and their fitness.
pub(crate) type GenerationObserver<'a> = dyn FnMut(&[Vec<Mutation>], &[f64]) + 'a;

/// One evolution: the task, the settings and run seed, the recorder every episode goes
/// through, who is shown each generation, and where it goes on from and may stop.
pub struct Evolution<'a, 'p, 'o> {
    /// The task.
    pub env: &'a EnvConfig,
    /// The Deep GA settings.
    pub cfg: &'a DeepGaConfig,
    /// The run seed.
    pub seed: u32,
    /// The run's recorder: every episode is counted through it.
    pub recorder: &'a mut Recorder<'p>,
    /// Shown every fully evaluated generation: the individuals' chains by slot and their
    /// fitness.
    pub observe: &'a mut GenerationObserver<'o>,
    /// The checkpoint's state to go on from, if one was usable.
    pub resume: Option<DeepGaState>,
    /// The run's safe points; `None` (a bench, a test) checkpoints and stops nowhere.
    pub points: Option<&'a mut SafePoints>,
}

/// `evolve`, showing `observe` every fully evaluated generation.
pub fn evolve_observed(
    evolution: Evolution<'_, '_, '_>,
) -> Result<(Option<Vec<Mutation>>, GaStats), RunError> {
    let Evolution { env, cfg, seed, recorder, observe, resume, mut points } = evolution;
    let probe = EpisodeRunner::new(env)?;
    let shape = MlpShape::paper(probe.obs_dim(), probe.act_dim(), cfg.hidden_activation)
        .map_err(policy_err)?;
    drop(probe);
    crate::policy::warm_up();
    let workers = Workers::for_current_pool(|| GaWorker::new(env, &shape))?;
    let max_item_steps = (env.horizon() * cfg.episodes_per_eval) as u64;
    refuse_what_cannot_run(env, cfg, recorder, shape.num_params(), max_item_steps)?;
    let ga = Ga {
        cfg,
        np: shape.num_params(),
        shape,
        workers,
        max_item_steps,
        wave_cap: WAVE_PER_THREAD * rayon::current_num_threads().max(1),
    };
    let (mut population, mut start) = Population::start(&ga, seed, resume)?;
    recorder.mark_search_start();
    loop {
        if !population.evaluate(&ga, recorder, &mut points, start)? {
            break;
        }
        start = 0;
        population.stats.generations += 1;
        observe(&population.chains, &population.fitness);
        if recorder.exhausted() {
            break;
        }
        population.breed(&ga)?;
        recorder.progress().on_message(&format!(
            "best {:.4}  generation {}",
            recorder.best_return(),
            population.stats.generations
        ));
    }
    let Population { best_chain, mut stats, .. } = population;
    for w in ga.workers.into_inner() {
        stats.rollout_time += w.rollout_time;
        stats.mutation_time += w.mutation_time;
    }
    Ok((best_chain, stats))
}

/// Refuses, before anything is allocated, a population whose two generations cannot fit
/// in memory (an allocation failure aborts) and an evaluation charged more than the
/// whole budget.
fn refuse_what_cannot_run(
    env: &EnvConfig,
    cfg: &DeepGaConfig,
    recorder: &Recorder<'_>,
    np: usize,
    max_item_steps: u64,
) -> Result<(), RunError> {
    let pop = cfg.population;
    let need = 2u64.saturating_mul(pop as u64).saturating_mul(np as u64).saturating_mul(4);
    if let Some(available) = available_memory_bytes()
        && need > available
    {
        return Err(crate::algos::settings::ConfigError::OutOfRange {
            flag: "population",
            value: pop.to_string(),
            expected: format!(
                "at most {}: two generations of {pop} policies of {np} f32 parameters need \
                 {:.1} GB, more than the {:.1} GB this machine has available",
                available / (2 * 4 * np as u64).max(1),
                need as f64 / 1e9,
                available as f64 / 1e9
            ),
        }
        .into());
    }
    // The last evaluation started under the cap runs to its end and is charged in full,
    // so a run may end up to one evaluation past its budget; one that cannot fit even
    // once would run its whole first evaluation on a budget it exceeds many times over.
    let budget = recorder.budget();
    if recorder.info().charge_per_episode.is_some() && max_item_steps > budget {
        return Err(crate::algos::settings::ConfigError::OutOfRange {
            flag: "episodes-per-eval",
            value: cfg.episodes_per_eval.to_string(),
            expected: format!(
                "at most {}: one evaluation is charged {max_item_steps} env steps ({} episodes \
                 of horizon {}), more than the budget {budget}",
                (budget / env.horizon() as u64).max(1),
                cfg.episodes_per_eval,
                env.horizon()
            ),
        }
        .into());
    }
    Ok(())
}

/// What stays fixed through an evolution: the settings, the policy's shape, the workers
/// and the sizes of an evaluation and a wave.
struct Ga<'a> {
    cfg: &'a DeepGaConfig,
    shape: MlpShape,
    np: usize,
    workers: Workers<GaWorker>,
    /// What one evaluation may be charged at most.
    max_item_steps: u64,
    wave_cap: usize,
}

/// The generation being evaluated, with what the next one is bred from.
struct Population {
    chains: Vec<Vec<Mutation>>,
    /// The members' parameters, `np` a member, and the buffer the next generation's go to.
    params: Vec<f32>,
    next_params: Vec<f32>,
    /// Each member's last episode: its children's safe mutations read it.
    episodes: Vec<Episode>,
    /// Members whose episode in `episodes` is this generation's (a resume lacks those
    /// evaluated before its checkpoint).
    episode_current: Vec<bool>,
    fitness: Vec<f64>,
    best_chain: Option<Vec<Mutation>>,
    /// Seeds and parent draws: one stream, independent of the parameter generators.
    rng: ChaCha8Rng,
    stats: GaStats,
}

impl Population {
    /// The first generation, or the checkpoint's; with the first member still to evaluate.
    fn start(
        ga: &Ga<'_>,
        seed: u32,
        resume: Option<DeepGaState>,
    ) -> Result<(Population, usize), RunError> {
        let (pop, np) = (ga.cfg.population, ga.np);
        let mut population = Population {
            chains: Vec::new(),
            params: vec![0.0f32; pop * np],
            next_params: vec![0.0f32; pop * np],
            episodes: vec![Episode::default(); pop],
            episode_current: vec![true; pop],
            fitness: vec![0.0f64; pop],
            best_chain: None,
            rng: ChaCha8Rng::seed_from_u64(0x6465_6570_6761_0000 ^ u64::from(seed)),
            stats: GaStats::default(),
        };
        let first_start = match resume {
            None => {
                let rng = &mut population.rng;
                population.chains =
                    (0..pop).map(|_| vec![Mutation::new(rng.random::<u32>(), 1.0)]).collect();
                0
            }
            Some(saved) => {
                population.rng = saved.rng.restore();
                population.fitness = saved.fitness;
                population.best_chain = saved.best_chain;
                let stats = &mut population.stats;
                stats.generations = saved.generations;
                stats.mutations = saved.mutations;
                stats.failed_mutations = saved.failed_mutations;
                stats.nan_fitnesses = saved.nan_fitnesses;
                population.episode_current[..saved.evaluated].fill(false);
                population.chains = saved.chains;
                saved.evaluated
            }
        };
        population
            .params
            .par_chunks_mut(np)
            .zip(population.chains.par_iter())
            .try_for_each(|(out, chain)| build_policy(&ga.shape, chain, out))
            .map_err(policy_err)?;
        Ok((population, first_start))
    }

    /// The checkpoint's state with members `0..evaluated` evaluated.
    fn state(&self, evaluated: usize) -> DeepGaState {
        DeepGaState {
            chains: self.chains.clone(),
            fitness: self.fitness.clone(),
            evaluated,
            rng: RngState::of(&self.rng),
            best_chain: self.best_chain.clone(),
            generations: self.stats.generations,
            mutations: self.stats.mutations,
            failed_mutations: self.stats.failed_mutations,
            nan_fitnesses: self.stats.nan_fitnesses,
        }
    }

    /// Evaluates members `start..`, in waves of the items certain to run under the cap,
    /// a safe point before each; false when the budget ended first.
    fn evaluate(
        &mut self,
        ga: &Ga<'_>,
        recorder: &mut Recorder<'_>,
        points: &mut Option<&mut SafePoints>,
        mut start: usize,
    ) -> Result<bool, RunError> {
        let (pop, np) = (ga.cfg.population, ga.np);
        while start < pop {
            if let Some(points) = points.as_deref_mut() {
                points.reach(recorder, || self.state(start))?;
            }
            let n = items_certain_to_run(recorder.remaining(), ga.max_item_steps, pop - start)
                .min(ga.wave_cap);
            if n == 0 {
                return Ok(false);
            }
            let params = &self.params;
            let wave: Vec<Result<Vec<EpisodeCount>, RunError>> = self.episodes[start..start + n]
                .par_iter_mut()
                .enumerate()
                .map(|(j, ep)| {
                    let i = start + j;
                    ga.workers.with(|w| {
                        w.evaluate(&params[i * np..(i + 1) * np], ga.cfg.episodes_per_eval, ep)
                    })
                })
                .collect();
            for (j, counts) in wave.into_iter().enumerate() {
                self.count(recorder, start + j, &counts?);
            }
            start += n;
        }
        Ok(true)
    }

    /// Member `i`'s episodes through the recorder, and its fitness.
    fn count(&mut self, recorder: &mut Recorder<'_>, i: usize, counts: &[EpisodeCount]) {
        let mut sum = 0.0;
        for c in counts {
            if let Some(cut) = c.cut {
                recorder.note_cut(cut);
            }
            if recorder.episode(c.steps, c.ret, c.reached_goal) {
                self.best_chain = Some(self.chains[i].clone());
            }
            sum += c.ret;
        }
        self.fitness[i] = sum / counts.len() as f64;
        self.episode_current[i] = true;
        if self.fitness[i].is_nan() {
            self.stats.nan_fitnesses += 1;
        }
    }

    /// Selection and the seeds of the next generation, drawn in slot order, then the
    /// children by safe mutation; the next generation replaces this one.
    fn breed(&mut self, ga: &Ga<'_>) -> Result<(), RunError> {
        let (pop, cfg) = (ga.cfg.population, ga.cfg);
        let ranked = rank(&self.fitness);
        let parents = assign_parents(&ranked, pop, cfg.truncation, &mut self.rng);
        let seeds: Vec<u32> =
            (0..pop).map(|s| if s < cfg.elites { 0 } else { self.rng.random::<u32>() }).collect();
        let made = self.mutations(ga, &parents, &seeds)?;
        let (np, params) = (ga.np, &self.params);
        self.next_params
            .par_chunks_mut(np)
            .enumerate()
            .try_for_each(|(slot, out)| {
                let p = parents[slot];
                let parent = &params[p * np..(p + 1) * np];
                match &made[slot] {
                    None => {
                        out.copy_from_slice(parent);
                        Ok(())
                    }
                    Some(o) => mutate_into(&ga.shape, parent, o.mutation(), out),
                }
            })
            .map_err(policy_err)?;
        let mut next_chains = Vec::with_capacity(pop);
        for (slot, r) in made.into_iter().enumerate() {
            let mut chain = self.chains[parents[slot]].clone();
            if let Some(o) = r {
                self.stats.mutations += 1;
                self.stats.failed_mutations += u64::from(o.failed);
                chain.push(o.mutation());
            }
            next_chains.push(chain);
        }
        self.chains = next_chains;
        std::mem::swap(&mut self.params, &mut self.next_params);
        Ok(())
    }

    /// Each mutated slot's safe mutation (`None` for an elite's copy), with the slots
    /// grouped by parent so each distinct parent's primal pass is computed once for all
    /// its children.
    fn mutations(
        &mut self,
        ga: &Ga<'_>,
        parents: &[usize],
        seeds: &[u32],
    ) -> Result<Vec<Option<SafeMutationOutcome>>, RunError> {
        let np = ga.np;
        let groups = children_by_parent(parents, ga.cfg.elites);
        // After a resume: the parents evaluated before the checkpoint run their (same)
        // episode again, uncounted, for their children's safe mutations.
        for (p, _) in &groups {
            if !self.episode_current[*p] {
                let parent = &self.params[p * np..(p + 1) * np];
                ga.workers.with(|w| w.evaluate(parent, 1, &mut self.episodes[*p]))?;
                self.episode_current[*p] = true;
            }
        }
        let grouped: Vec<Result<Vec<SafeMutationOutcome>, RunError>> = groups
            .par_iter()
            .map(|(p, slots)| {
                let parent = &self.params[p * np..(p + 1) * np];
                let seeds = slots.iter().map(|&s| seeds[s]);
                ga.workers.with(|w| {
                    w.magnitudes(&ga.shape, parent, &self.episodes[*p], seeds, ga.cfg.dmax)
                })
            })
            .collect();
        let mut made: Vec<Option<SafeMutationOutcome>> = vec![None; parents.len()];
        for ((_, slots), outcomes) in groups.iter().zip(grouped) {
            for (&slot, o) in slots.iter().zip(outcomes?) {
                made[slot] = Some(o);
            }
        }
        Ok(made)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranking_is_descending_and_stable() {
        assert_eq!(rank(&[0.1, 0.5, 0.1, -1.0, 0.5]), vec![1, 4, 0, 2, 3]);
    }

    #[test]
    fn a_nan_fitness_ranks_last() {
        let nan = f64::NAN;
        assert_eq!(rank(&[nan, 0.5, f64::NEG_INFINITY, -nan, -2.0]), vec![1, 4, 2, 0, 3]);
    }

    #[test]
    fn children_are_grouped_by_parent_in_slot_order() {
        let groups = children_by_parent(&[4, 2, 4, 7, 2, 4], 1);
        assert_eq!(groups, vec![(2, vec![1, 4]), (4, vec![2, 5]), (7, vec![3])]);
    }

    #[test]
    fn slots_follow_the_truncation_rule() {
        let ranked: Vec<usize> = (0..10).rev().collect();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let parents = assign_parents(&ranked, 10, 3, &mut rng);
        assert_eq!(&parents[..3], &[9, 8, 7]);
        assert!(parents[3..].iter().all(|p| [9, 8, 7].contains(p)));
    }
}
