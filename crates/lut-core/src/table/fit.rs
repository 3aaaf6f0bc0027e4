//! A fit of the samples: the base model plus the interpolated residual. This is the smooth,
//! unbounded ray -> pixel function that a [`Table`](crate::Table) limits to its coverage, and
//! what the leave-one-out checks refit without each sample.

use super::base_model::BaseModel;
use super::natural::{Gradients, Query, ResidualField};
use super::smoothing::smooth;
use crate::error::{Error, Parameter, Result};
use crate::samples::Sample;
use nalgebra::Point2;

/// Base model and residual field, both in the samples' pixel frame.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    pub(crate) base: BaseModel,
    pub(crate) residual: ResidualField,
}

impl Fit {
    /// Fits the base model to the samples and interpolates what it leaves.
    pub(crate) fn new(samples: &[Sample]) -> Result<Self> {
        Self::fitted(samples, Gradients::Linear)
    }

    /// [`Fit::new`] for a model's exact samples: the residual's gradients at the samples from
    /// local quadratic fits ([`Gradients::Quadratic`]).
    pub(crate) fn exact(samples: &[Sample]) -> Result<Self> {
        Self::fitted(samples, Gradients::Quadratic)
    }

    fn fitted(samples: &[Sample], gradients: Gradients) -> Result<Self> {
        let points: Vec<([f64; 2], Point2<f64>)> = samples
            .iter()
            .map(|s| (s.ray.azimuthal(), s.pixel))
            .collect();
        let base = BaseModel::fit(&points)?;
        Self::with_base_and(base, &points, gradients)
    }

    /// The fit of the samples with their residual smoothed by `weight` (0: [`Fit::new`]; see
    /// [`smoothing`](super::smoothing)).
    pub(crate) fn smoothed(samples: &[Sample], weight: f64) -> Result<Self> {
        let fit = Self::new(samples)?;
        if weight == 0.0 {
            return Ok(fit);
        }
        let positions: Vec<[f64; 2]> = samples.iter().map(|s| s.ray.azimuthal()).collect();
        let residuals: Vec<[f64; 2]> = samples
            .iter()
            .map(|s| {
                let r = s.pixel - fit.base.pixel(s.ray.azimuthal());
                [r.x, r.y]
            })
            .collect();
        let smoothed = smooth(&fit.residual, &positions, &residuals, weight).ok_or_else(|| {
            Error::parameter(
                Parameter::SmoothingWeight,
                format!(
                    "smoothing weight {weight}: the samples' roughness cannot be measured (two \
                 share a position)"
                ),
            )
        })?;
        let points: Vec<([f64; 2], [f64; 2])> = positions.into_iter().zip(smoothed).collect();
        Ok(Fit {
            residual: ResidualField::new(&points, Gradients::Linear)?,
            base: fit.base,
        })
    }

    /// The fit for a given base model (as stored in a `.lut` file).
    pub(crate) fn with_base(base: BaseModel, points: &[([f64; 2], Point2<f64>)]) -> Result<Self> {
        Self::with_base_and(base, points, Gradients::Linear)
    }

    fn with_base_and(
        base: BaseModel,
        points: &[([f64; 2], Point2<f64>)],
        gradients: Gradients,
    ) -> Result<Self> {
        let residuals: Vec<([f64; 2], [f64; 2])> = points
            .iter()
            .map(|(p, px)| {
                let r = px - base.pixel(*p);
                (*p, [r.x, r.y])
            })
            .collect();
        Ok(Fit {
            residual: ResidualField::new(&residuals, gradients)?,
            base,
        })
    }

    /// A query handle for one thread.
    pub(crate) fn query(&self) -> FitQuery<'_> {
        FitQuery {
            base: &self.base,
            residual: self.residual.query(),
        }
    }
}

/// Evaluates a [`Fit`] with reusable scratch space.
pub(crate) struct FitQuery<'a> {
    base: &'a BaseModel,
    residual: Query<'a>,
}

impl FitQuery<'_> {
    /// The fitted pixel at an azimuthal-plane point, in the samples' frame.
    pub(crate) fn pixel(&mut self, p: [f64; 2]) -> Point2<f64> {
        let r = self.residual.residual(p);
        self.base.pixel(p) + nalgebra::Vector2::new(r[0], r[1])
    }
}
