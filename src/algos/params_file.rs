//! The side file `trial-<k>.params.bin` of the algorithms whose best policy is a
//! parameter vector (TRPO and the ES family): little-endian f32, beside the record.
//! One format and one writer, so `replay` reads every one the same way.

use std::path::Path;

use crate::run::RunError;
use crate::run::recorder::{BestPolicy, Recorder, write_atomic};

/// The parameters as the side file stores them: little-endian f32.
pub(crate) fn params_bytes(params: &[f32]) -> Vec<u8> {
    params.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The parameters a side file's bytes hold (a trailing partial value is dropped; readers
/// check the length against their policy's first).
pub(crate) fn params_from_bytes(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// Writes `params` as the side file of the run `recorder` records (beside its record),
/// and returns the record's `best_policy` naming it: the episode `episode` of
/// iteration or generation `iteration`.
pub(crate) fn write_best_params(
    recorder: &Recorder<'_>,
    params: &[f32],
    iteration: u64,
    episode: u64,
) -> Result<BestPolicy, RunError> {
    let file = write_params_side_file(recorder, params)?;
    Ok(BestPolicy::ParamsFile { params_file: file, iteration, episode })
}

/// Writes `params` as the side file of the run `recorder` records and returns its name.
pub(crate) fn write_params_side_file(
    recorder: &Recorder<'_>,
    params: &[f32],
) -> Result<String, RunError> {
    let file = recorder.info().location().file_name(".params.bin");
    let dir = recorder.json_path().parent().unwrap_or(Path::new(""));
    write_atomic(&dir.join(&file), &params_bytes(params))?;
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_file_bytes_are_little_endian_f32() {
        let b = params_bytes(&[1.0, -2.5]);
        assert_eq!(b, [0, 0, 128, 63, 0, 0, 32, 192]);
        assert_eq!(params_from_bytes(&b), [1.0, -2.5]);
    }
}
