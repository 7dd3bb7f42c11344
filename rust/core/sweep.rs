//! Sweeps (issue 5).
