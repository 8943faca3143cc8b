//! The torque-driven prediction engine (Chapters 3-4). So far: the model assembled from data, the
//! evaluation of one candidate motion into its cost terms (the problem), and the routine of Figure
//! 3.4 (feasibility stage, degree-elevation loop; not yet validated end to end, see `routine`).

pub mod evaluate;
pub mod model;
pub mod routine;

pub use evaluate::{evaluate, Evaluation, Sample};
pub use model::{ErrorWeights, PredictModel};
