//! `mctspo replay`: a run's best policy rebuilt and rerun; exit 1 when its return is not
//! the recorded one.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct ReplayArgs {
    file: PathBuf,
}

pub fn replay(a: &ReplayArgs) -> Result<ExitCode> {
    let r = mctspo::algos::replay(&a.file)?;
    crate::emit(&format!("return={}", r.ret));
    if let Some(m) = r.mean_policy_return {
        crate::emit(&format!("mean_policy_return={m}"));
    }
    if r.ret == r.recorded {
        return Ok(ExitCode::SUCCESS);
    }
    note!("replay: return {} differs from the recorded best_return {}", r.ret, r.recorded);
    if r.forward_kernel != r.recorded_kernel {
        note!(
            "replay: the record ran forward kernel `{}`, this build `{}`: other arithmetic \
             gives other floats",
            r.recorded_kernel,
            r.forward_kernel
        );
    }
    Ok(ExitCode::from(1))
}
