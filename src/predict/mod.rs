//! The torque-driven prediction engine (Chapters 3-4). So far: the model assembled from data and
//! the evaluation of one candidate motion into its cost terms (the problem half); the optimisation
//! routine (feasibility stage, degree elevation loop) comes next.

pub mod evaluate;
pub mod model;

pub use evaluate::{evaluate, Evaluation, Sample};
pub use model::{ErrorWeights, PredictModel};
