//! Training the RRF's networks: f64 back-propagation, the streaming
//! least-squares problem, and the leaf trainer that produces an
//! [`rrf_core::model::Leaf`].

mod init;
mod network;
mod problem;
mod trainer;

pub use init::Initialisation;
pub use network::{Activations, Network};
pub use problem::{DEFAULT_BLOCK_SAMPLES, MlpProblem, Samples};
pub(crate) use trainer::encoded_targets;
pub use trainer::{
    AUTO_SAMPLES_PER_LIGHT, Holdout, ITERATIONS_PAST_DEADLINE, MIN_HOLDOUT_LIGHTS, MlpTrainer, Refit,
    SAMPLES_PER_WEIGHT, TrainWarning, TrainedLeaf, distinct_lights, light_ids, noise_floor,
};
