//! Novelty search with evolution strategies (`--algo novelty-search`; Conti et al. 2018,
//! "Improving Exploration in Evolution Strategies for Deep Reinforcement Learning via a
//! Population of Novelty-Seeking Agents"; docs/algorithms.md §9), as
//! `uber-research/deep-neuroevolution`'s `es_distributed/nses.py` computes it, in its
//! two variants: NS-ES (`--variant ns-es`) and NSR-ES (`--variant nsr-es`).
//!
//! A meta-population of M agents, each an OpenAI-ES mean with its own Adam, and an
//! archive of behaviour characteristics (BC: a point the task's spec declares, such as
//! where the body ends up; `Env::behaviour`). An agent's novelty is the mean distance
//! from its BC to the k nearest archive entries ([`novelty`]). At start every agent is
//! rolled out once and its BC archived. A generation: one agent is drawn with
//! probability proportional to its novelty ([`select_agent`]); antithetic
//! perturbations of it are rolled out (one episode each, from the shared noise table);
//! their novelties against the archive (NS-ES), or the mean of their reward and novelty
//! centred ranks (NSR-ES), weight the estimate; the agent takes one Adam step with
//! weight decay, is rolled out once, and that BC joins the archive. The policies and
//! tasks here are deterministic, so one rollout gives the BC the reference averages
//! over five.
//!
//! Every episode (the perturbations and the agents' own rollouts) is counted by the
//! recorder and charged like Deep GA; the best return is the best episode, its
//! parameters in `trial-<k>.params.bin`.

mod archive;

pub(crate) use archive::{novelty, select_agent};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Map, json};

use crate::algos::RunError;
use crate::algos::algorithm::{Algorithm, Outcome};
use crate::algos::es::es_step_settings;
use crate::algos::es::perturbation::{EsRollout, PerturbationWorker, perturbation};
use crate::algos::es::search::{
    BestEpisode, EsSearch, Perturbed, best_params_file, count_episode, es_algorithm_methods,
};
use crate::algos::es::{Adam, antithetic_step, centred_ranks};
use crate::algos::parallel::items_certain_to_run;
use crate::algos::settings::{
    Check, ConfigError, RawSettings, algo_settings, choice_setting, hidden_activation_setting,
};
use crate::envs::Family;
use crate::policy::{MlpShape, Mutation, glorot_init, mutate_into};
use crate::run::RunSpec;
use crate::run::checkpoint_file::RngState;
use crate::run::driver::Run;
use crate::run::recorder::Recorder;

/// The most agents a run may have (pairs: the ES family's [`MAX_PAIRS`](crate::algos::es::MAX_PAIRS)).
pub(crate) const MAX_AGENTS: usize = 1000;

/// What weights a perturbation: its novelty alone, or novelty and reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// NS-ES: the centred ranks of the novelties.
    NsEs,
    /// NSR-ES: the mean of the centred ranks of the novelties and of the returns.
    NsrEs,
}

impl Variant {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Variant::NsEs => "ns-es",
            Variant::NsrEs => "nsr-es",
        }
    }
}

choice_setting!(Variant, "ns-es or nsr-es", ["ns-es" => Variant::NsEs, "nsr-es" => Variant::NsrEs]);

algo_settings! {
    /// Novelty search (`--algo novelty-search`).
    pub struct NoveltySearchConfig for "novelty-search" {
        variant: Variant = |_| Variant::NsrEs, flag "variant", label Label::Grid(""),
            check Check::Any, default_help "nsr-es",
            help "Novelty search variant: ns-es (novelty alone) or nsr-es (novelty and reward).";
        agents: usize = |_| 5, flag "agents", label Label::IfChanged("m"),
            check Check::Count { min: 1, max: MAX_AGENTS },
            default_help "5 (the reference's population_size)", help "Novelty search meta-population size M.";
        neighbours: usize = |_| 10, flag "neighbours", label Label::IfChanged("k"),
            check Check::Count { min: 1, max: 1_000_000 },
            default_help "10", help "Novelty search: archive neighbours k a novelty averages over.";
        sigma: f64 = |_| 0.02, flag "sigma", label Label::IfChanged("sigma"), check Check::Positive,
            default_help "0.02 (the starter's noise_stdev)", help "ES perturbation standard deviation sigma.";
        shared es_step_settings;
        shared hidden_activation_setting;
    }
}

impl NoveltySearchConfig {
    fn check_together(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// One episode's count and where it ended.
#[derive(Clone, Debug)]
struct Rollout {
    counts: EsRollout,
    behaviour: Vec<f64>,
}

/// One episode of `theta` moved by `m` (or `theta` itself), with its behaviour.
fn evaluate(
    w: &mut PerturbationWorker,
    shape: &MlpShape,
    theta: &[f32],
    m: Option<Mutation>,
) -> Result<Rollout, RunError> {
    let counts = w.evaluate(shape, theta, m)?;
    Ok(Rollout { counts, behaviour: w.behaviour().to_vec() })
}

/// One meta-population member.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Agent {
    theta: Vec<f32>,
    adam: Adam,
    /// The BC of `theta` (rolled out once whenever `theta` changes).
    behaviour: Vec<f64>,
}

/// The generation in progress: the agent drawn, the directions and what their episodes
/// gave so far.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Generation {
    agent: usize,
    seeds: Vec<u32>,
    returns: Vec<f64>,
    behaviours: Vec<Vec<f64>>,
}

/// A novelty-search run's own part of a checkpoint, between two waves.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NoveltySearchState {
    agents: Vec<Agent>,
    archive: Vec<Vec<f64>>,
    generation: Option<Generation>,
    rng: RngState,
    /// The best episode; `episode` numbers the episodes of a generation: the
    /// perturbations 0..2n, the agent's own rollout 2n, and (generation 0) the start's
    /// rollouts 2n + 1 + agent.
    best: Option<BestEpisode>,
    generations: u64,
    selections: Vec<u64>,
}

impl NoveltySearchState {
    fn check_restored(
        &self,
        np: usize,
        agents: usize,
        pairs: usize,
        bc: usize,
    ) -> Result<(), String> {
        if self.agents.len() != agents || self.selections.len() != agents {
            return Err(format!(
                "{} agents ({} selection counts) of {agents}",
                self.agents.len(),
                self.selections.len()
            ));
        }
        for a in &self.agents {
            if a.theta.len() != np || a.behaviour.len() != bc {
                return Err(format!(
                    "an agent of {} parameters and {} coordinates",
                    a.theta.len(),
                    a.behaviour.len()
                ));
            }
            a.adam.check_dim(np)?;
        }
        if self.archive.iter().any(|b| b.len() != bc) {
            return Err(format!("an archive entry without {bc} coordinates"));
        }
        if self.best.as_ref().is_some_and(|b| b.params.len() != np) {
            return Err("a best policy of another size".into());
        }
        if let Some(g) = &self.generation {
            let fits = g.agent < agents
                && g.seeds.len() == pairs
                && g.returns.len() <= 2 * pairs
                && g.behaviours.len() <= 2 * pairs
                && g.behaviours.iter().all(|b| b.len() == bc);
            if !fits {
                return Err("a generation in progress that does not fit the settings".into());
            }
        }
        Ok(())
    }
}

/// Novelty search in the registry.
pub struct NoveltySearchAlgorithm;

impl Algorithm for NoveltySearchAlgorithm {
    const NAME: &'static str = "novelty-search";
    const DISPLAY_NAME: &'static str = "Novelty search";
    const COLOUR: (u8, u8, u8) = (140, 0, 200);
    type Settings = NoveltySearchConfig;
    type State = NoveltySearchState;

    es_algorithm_methods!();

    /// NS-ES and NSR-ES at the reference's settings.
    fn table1_grid(_: Family) -> Vec<RawSettings> {
        ["ns-es", "nsr-es"].map(|v| RawSettings::from_pairs(&[("variant", v)])).to_vec()
    }

    fn quick_grid(family: Family) -> Vec<RawSettings> {
        Self::table1_grid(family)
    }

    fn check_resume(
        spec: &RunSpec,
        cfg: &NoveltySearchConfig,
        state: &NoveltySearchState,
    ) -> Result<(), String> {
        let (obs, act) = (spec.env.spec.obs_dim, spec.env.spec.act_dim);
        let shape = MlpShape::paper(obs, act, cfg.hidden_activation).map_err(|e| e.to_string())?;
        let bc = spec.env.spec.behaviour.len();
        state.check_restored(shape.num_params(), cfg.agents, cfg.pairs, bc)
    }

    fn search(
        spec: &RunSpec,
        cfg: &NoveltySearchConfig,
        run: &mut Run<'_>,
        resume: Option<NoveltySearchState>,
    ) -> Result<Outcome, RunError> {
        let Run { recorder, points } = run;
        if spec.env.spec.behaviour.is_empty() {
            return Err(RunError::NoBehaviour {
                env: spec.env.name().to_string(),
                algo: NoveltySearchAlgorithm::NAME,
            });
        }
        let es = EsSearch::new(spec, cfg.hidden_activation, cfg.pairs, cfg.sigma)?;
        recorder.mark_search_start();
        let mut state = match resume {
            Some(saved) => saved,
            None => match NoveltySearchState::first(spec.seed, cfg, &es, recorder)? {
                Ok(state) => state,
                // The budget ended before every agent was rolled out.
                Err(best) => return finish(recorder, &best, 0, &[]),
            },
        };
        loop {
            if state.generation.is_none() {
                state.draw_generation(cfg);
            }
            let whole = es.perturbations(
                recorder,
                points,
                &mut state,
                |s| {
                    let g = s.generation.as_ref().expect("a generation in progress");
                    Perturbed {
                        theta: &s.agents[g.agent].theta,
                        seeds: &g.seeds,
                        done: g.returns.len(),
                    }
                },
                |w, theta, m| evaluate(w, &es.shape, theta, Some(m)),
                |recorder, state, j, r: Rollout| {
                    let g = state.generation.as_mut().expect("a generation in progress");
                    let theta = &state.agents[g.agent].theta;
                    count_episode(
                        recorder,
                        &mut state.best,
                        &r.counts,
                        state.generations,
                        j as u64,
                        || {
                            let mut p = vec![0.0f32; es.np];
                            mutate_into(
                                &es.shape,
                                theta,
                                perturbation(&g.seeds, es.sigma, j),
                                &mut p,
                            )?;
                            Ok(p)
                        },
                    )?;
                    g.returns.push(r.counts.ret);
                    g.behaviours.push(r.behaviour);
                    Ok(())
                },
            )?;
            if !whole || items_certain_to_run(recorder.remaining(), es.horizon, 1) == 0 {
                break;
            }
            state.finish_generation(cfg, &es, recorder)?;
            recorder.progress().on_message(&format!(
                "best {:.4}  generation {}  archive {}",
                recorder.best_return(),
                state.generations,
                state.archive.len()
            ));
            if recorder.exhausted() {
                break;
            }
        }
        finish(recorder, &state.best, state.generations, &state.selections).map(|mut o| {
            o.extra.insert("archive_size".into(), json!(state.archive.len()));
            o
        })
    }
}

impl NoveltySearchState {
    /// The start: the agents' inits (and every draw after, one stream of the run seed),
    /// each rolled out once and its BC archived; or, when the budget ends before every
    /// agent is rolled out, the best of those that were.
    fn first(
        seed: u32,
        cfg: &NoveltySearchConfig,
        es: &EsSearch,
        recorder: &mut Recorder<'_>,
    ) -> Result<Result<Self, Option<BestEpisode>>, RunError> {
        let mut rng = ChaCha8Rng::seed_from_u64(0x6e6f_7665_6c74_7900 ^ u64::from(seed));
        let mut thetas = Vec::with_capacity(cfg.agents);
        for _ in 0..cfg.agents {
            let mut theta = vec![0.0f32; es.np];
            glorot_init(&es.shape, rng.random::<u32>(), &mut theta)?;
            thetas.push(theta);
        }
        let n = items_certain_to_run(recorder.remaining(), es.horizon, cfg.agents);
        let rolled: Vec<Result<Rollout, RunError>> = thetas[..n]
            .par_iter()
            .map(|t| es.workers.with(|w| evaluate(w, &es.shape, t, None)))
            .collect();
        let mut best = None;
        let mut agents = Vec::with_capacity(cfg.agents);
        for (i, (theta, r)) in thetas.into_iter().zip(rolled).enumerate() {
            let r = r?;
            // Numbered after generation 0's perturbations (0..2n) and its agent's
            // rollout (2n), so every episode has its own (generation, episode).
            let episode = (es.episodes + 1 + i) as u64;
            count_episode(recorder, &mut best, &r.counts, 0, episode, || Ok(theta.clone()))?;
            agents.push(Agent {
                theta,
                adam: Adam::new(es.np, cfg.learning_rate),
                behaviour: r.behaviour,
            });
        }
        if agents.len() < cfg.agents {
            return Ok(Err(best));
        }
        let archive = agents.iter().map(|a| a.behaviour.clone()).collect();
        Ok(Ok(NoveltySearchState {
            agents,
            archive,
            generation: None,
            rng: RngState::of(&rng),
            best,
            generations: 0,
            selections: vec![0; cfg.agents],
        }))
    }

    /// A new generation: an agent drawn by novelty, and its directions.
    fn draw_generation(&mut self, cfg: &NoveltySearchConfig) {
        let novelties: Vec<f64> = self
            .agents
            .iter()
            .map(|a| novelty(&self.archive, &a.behaviour, cfg.neighbours))
            .collect();
        let mut rng = self.rng.restore();
        let agent = select_agent(&novelties, rng.random::<f64>());
        let seeds = (0..cfg.pairs).map(|_| rng.random::<u32>()).collect();
        self.rng = RngState::of(&rng);
        self.selections[agent] += 1;
        self.generation = Some(Generation {
            agent,
            seeds,
            returns: Vec::with_capacity(2 * cfg.pairs),
            behaviours: Vec::with_capacity(2 * cfg.pairs),
        });
    }

    /// The update, then the agent's own rollout, whose BC joins the archive.
    fn finish_generation(
        &mut self,
        cfg: &NoveltySearchConfig,
        es: &EsSearch,
        recorder: &mut Recorder<'_>,
    ) -> Result<(), RunError> {
        let g = self.generation.take().expect("a generation in progress");
        let weights = perturbation_weights(cfg, &self.archive, &g);
        let agent = &mut self.agents[g.agent];
        update(agent, &g.seeds, &weights, cfg.weight_decay, es.np);
        let r = es.workers.with(|w| evaluate(w, &es.shape, &agent.theta, None))?;
        let episode = es.episodes as u64;
        let theta = agent.theta.clone();
        count_episode(recorder, &mut self.best, &r.counts, self.generations, episode, || {
            Ok(theta)
        })?;
        agent.behaviour = r.behaviour.clone();
        self.archive.push(r.behaviour);
        self.generations += 1;
        Ok(())
    }
}

/// Each episode's weight in the estimate: the centred ranks of the novelties (NS-ES),
/// or their mean with the centred ranks of the returns (NSR-ES).
fn perturbation_weights(
    cfg: &NoveltySearchConfig,
    archive: &[Vec<f64>],
    g: &Generation,
) -> Vec<f64> {
    let novelties: Vec<f64> =
        g.behaviours.iter().map(|b| novelty(archive, b, cfg.neighbours)).collect();
    let by_novelty = centred_ranks(&novelties);
    match cfg.variant {
        Variant::NsEs => by_novelty,
        Variant::NsrEs => {
            let by_return = centred_ranks(&g.returns);
            by_novelty.iter().zip(&by_return).map(|(n, r)| (n + r) / 2.0).collect()
        }
    }
}

/// One Adam step of the agent along the antithetic estimate of `weights`.
fn update(agent: &mut Agent, seeds: &[u32], weights: &[f64], weight_decay: f64, np: usize) {
    antithetic_step(&mut agent.theta, &mut agent.adam, seeds, weights, weight_decay, np);
}

/// The best episode's side file and the record's counters.
fn finish(
    recorder: &Recorder<'_>,
    best: &Option<BestEpisode>,
    generations: u64,
    selections: &[u64],
) -> Result<Outcome, RunError> {
    let best_policy = best_params_file(recorder, best)?;
    let mut extra = Map::new();
    extra.insert("generations".into(), json!(generations));
    extra.insert("agent_selections".into(), json!(selections));
    Ok(Outcome { best_policy, extra })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{Activation, direction};

    fn config(variant: Variant) -> NoveltySearchConfig {
        let mut c = NoveltySearchConfig::defaults(Family::Classic);
        c.variant = variant;
        c.neighbours = 1;
        c
    }

    /// Two pairs on a 1-D archive {0, 10}: BCs 1, 4, 9, 5 have novelties (nearest
    /// entry) 1, 4, 1, 5, returns 0.3, 0.1, 0.2, 0.4.
    fn generation() -> Generation {
        Generation {
            agent: 0,
            seeds: vec![1, 2],
            returns: vec![0.3, 0.1, 0.2, 0.4],
            behaviours: vec![vec![1.0], vec![4.0], vec![9.0], vec![5.0]],
        }
    }

    #[test]
    fn ns_es_weights_are_the_centred_ranks_of_novelty() {
        let archive = vec![vec![0.0], vec![10.0]];
        let w = perturbation_weights(&config(Variant::NsEs), &archive, &generation());
        // Novelties 1, 4, 1, 5: ranks 0, 2, 1, 3 (the tie in index order), over 3.
        let expect = [-0.5, 1.0 / 6.0, -1.0 / 6.0, 0.5];
        for (a, b) in w.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{w:?}");
        }
    }

    #[test]
    fn nsr_es_weights_average_the_novelty_and_reward_ranks() {
        let archive = vec![vec![0.0], vec![10.0]];
        let w = perturbation_weights(&config(Variant::NsrEs), &archive, &generation());
        // Reward ranks 2, 0, 1, 3 -> 1/6, -1/2, -1/6, 1/2; novelty ranks as above.
        let expect = [(-0.5 + 1.0 / 6.0) / 2.0, (1.0 / 6.0 - 0.5) / 2.0, -1.0 / 6.0, 0.5];
        for (a, b) in w.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{w:?}");
        }
    }

    #[test]
    fn the_update_climbs_the_weighted_directions() {
        // Weights favouring +eps of seed 1 (pair 0) step theta along d(1), by Adam's
        // first step of about the step size per coordinate in sign(d) (not quite for a
        // tiny d, where Adam's epsilon weighs).
        let shape = MlpShape::paper(2, 1, Activation::Relu).unwrap();
        let np = shape.num_params();
        let mut agent =
            Agent { theta: vec![0.0; np], adam: Adam::new(np, 0.01), behaviour: vec![0.0] };
        update(&mut agent, &[1], &[0.5, -0.5], 0.0, np);
        let d = direction(np, 1);
        for (t, &dj) in agent.theta.iter().zip(d) {
            if dj.abs() > 1e-3 {
                assert!((f64::from(*t) - 0.01 * f64::from(dj.signum())).abs() < 1e-4, "{t} {dj}");
            }
        }
    }
}
