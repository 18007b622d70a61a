//! Typed wrappers around upstream programs.
