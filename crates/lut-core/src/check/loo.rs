//! Leave-one-out checks: predict every sample from all the others.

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
    let all: Vec<usize> = (0..samples.len()).collect();
    leave_one_out_at(samples, &all, predict)
}

/// [`leave_one_out`] of the samples at `indices` only, in that order.
pub(crate) fn leave_one_out_at<F>(
    samples: &[Sample],
    indices: &[usize],
    predict: F,
) -> Vec<Option<Vector2<f64>>>
where
    F: Fn(&[Sample], &Sample) -> Option<Point2<f64>> + Sync + Send,
{
    map_range(indices.len(), |k| {
        let i = indices[k];
        let others: Vec<Sample> = samples
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, s)| *s)
            .collect();
        predict(&others, &samples[i]).map(|p| p - samples[i].pixel)
    })
}
