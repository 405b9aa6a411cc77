//! Latin hypercube designs, sphere sampling and sample-quality metrics.
//!
//! Work in progress: see the issue tracker (issues 3, 4, 6).
