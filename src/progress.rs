//! Progress bars on stderr (indicatif): one for a run, one overall bar for a sweep.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::record::Progress;

/// A run's bar: env steps against the budget, best return, ETA.
pub struct RunBar {
    bar: ProgressBar,
}

impl RunBar {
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
}
