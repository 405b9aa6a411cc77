//! Scenes, BRDFs, ray casting, indirect-only path tracer and training-sample extraction.
//!
//! Work in progress: see the issue tracker (issues 3, 4, 6).
