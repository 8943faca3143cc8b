//! The torque-driven prediction engine (Chapters 3-4): the model assembled from data, the
//! evaluation of one candidate motion into its cost terms and residuals (the problem), and the
//! routine of Figure 3.4 (feasibility stage, degree-elevation loop). Not yet a command: the
//! `predict` stage (studies, outputs, plausibility checks) is the next step.

pub mod constrained;
pub mod evaluate;
pub mod model;
pub mod routine;

pub use evaluate::{evaluate, Evaluation, Sample};
pub use model::{Effort, ErrorWeights, PredictModel};
