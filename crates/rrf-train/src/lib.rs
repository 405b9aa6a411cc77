//! Levenberg-Marquardt training of radiance regression functions.
//!
//! Work in progress: see the issue tracker (issues 3, 4, 6).
