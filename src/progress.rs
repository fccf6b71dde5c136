//! Progress bars on stderr (indicatif): one for a run, one overall bar for a sweep.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::run::recorder::Progress;

/// A run's bar: env steps against the budget, best return, ETA.
pub struct RunBar {
    bar: ProgressBar,
}

impl RunBar {
    /// A bar for a run of `budget` steps; `hidden` draws nothing.
    pub fn new(budget: u64, hidden: bool) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some(budget),
            if hidden { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} steps  {msg}  eta {eta}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        RunBar { bar }
    }

    /// Leaves the bar at its last state.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for RunBar {
    fn on_episode(&self, env_steps: u64, _budget: u64, best_return: f64) {
        self.bar.set_position(env_steps);
        self.bar.set_message(format!("best {best_return:.4}"));
    }
    fn on_message(&self, message: &str) {
        self.bar.set_message(message.to_string());
    }
    fn on_note(&self, line: &str) {
        if self.bar.is_hidden() {
            crate::stderr::line(line);
        } else {
            self.bar.println(line);
        }
    }
}

/// A sweep's overall bar: env steps of all runs, runs done, ETA; a line per finished run.
pub struct SweepBar {
    bar: ProgressBar,
    total_runs: std::sync::atomic::AtomicUsize,
    done: std::sync::atomic::AtomicUsize,
}

impl SweepBar {
    /// A sweep's bar; `hidden` draws nothing.
    pub fn new(hidden: bool) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some(0),
            if hidden { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {msg} runs  {pos}/{len} steps  eta {eta}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        SweepBar {
            bar,
            total_runs: std::sync::atomic::AtomicUsize::new(0),
            done: std::sync::atomic::AtomicUsize::new(0),
        }
    }
    /// Leaves the bar at its last state.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl crate::sweep::SweepProgress for SweepBar {
    fn start(&self, runs: usize, env_steps: u64) {
        self.total_runs.store(runs, std::sync::atomic::Ordering::Relaxed);
        self.bar.set_length(env_steps);
        self.bar.set_message(format!("0/{runs}"));
    }
    fn run_steps(&self, delta: u64) {
        self.bar.inc(delta);
    }
    fn run_finished(&self, line: &str) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let total = self.total_runs.load(std::sync::atomic::Ordering::Relaxed);
        self.bar.set_message(format!("{done}/{total}"));
        self.note(line);
    }
    fn note(&self, line: &str) {
        if self.bar.is_hidden() {
            crate::stderr::line(line);
        } else {
            self.bar.println(line);
        }
    }
}

/// A count of things against their total (`mctspo video`'s frames).
pub struct CountBar {
    bar: ProgressBar,
}

impl CountBar {
    /// A bar counting `unit`s; `hidden` draws nothing.
    pub fn new(unit: &str, hidden: bool) -> Self {
        let bar = ProgressBar::with_draw_target(
            None,
            if hidden { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
        );
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit}  eta {{eta}}"
            ))
            .expect("a valid template")
            .progress_chars("=> "),
        );
        CountBar { bar }
    }

    /// `done` of `total`.
    pub fn set(&self, done: u64, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(done);
    }

    /// Leaves the bar at its last state.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
