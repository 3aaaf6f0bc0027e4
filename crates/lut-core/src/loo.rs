//! Leave-one-out checks: predict every sample from all the others.

use crate::fit::Fit;
use crate::parallel::map_range;
use crate::samples::Sample;
use nalgebra::{Point2, Vector2};

/// For each sample, `predict(others, sample)` with `others` all the other samples, minus the
/// measured pixel: the leave-one-out error vector. `None` where `predict` has no answer (too
/// few samples left for a fit).
pub(crate) fn leave_one_out<F>(samples: &[Sample], predict: F) -> Vec<Option<Vector2<f64>>>
where
    F: Fn(&[Sample], &Sample) -> Option<Point2<f64>> + Sync + Send,
{
    map_range(samples.len(), |i| {
        let others: Vec<Sample> = samples
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, s)| *s)
            .collect();
        predict(&others, &samples[i]).map(|p| p - samples[i].pixel)
    })
}

/// Leave-one-out errors of the table's fit (base model plus residual interpolation).
pub(crate) fn loo_errors(samples: &[Sample]) -> Vec<Option<Vector2<f64>>> {
    leave_one_out(samples, |others, s| {
        let fit = Fit::new(others).ok()?;
        Some(fit.query().pixel(s.ray.azimuthal()))
    })
}
