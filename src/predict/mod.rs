//! The prediction engine (Chapters 3-5): the model assembled from data, the controls (Bézier paths)
//! and their initial values, the evaluation of one candidate motion into its cost terms and
//! residuals (the problem), and the routine of Figure 3.4 (feasibility stage, constrained stage,
//! degree elevation). `sts-lab predict` runs it per study case.

pub mod case;
pub mod constrained;
pub mod controls;
pub mod evaluate;
pub mod model;
pub mod muscle_forces;
pub mod record;
pub mod routine;
pub mod search;
pub mod study;
pub mod summary;
pub mod termination;

pub use evaluate::{evaluate, samples_at, Evaluation, Sample};
pub use model::{Effort, ErrorWeights, PredictModel};
