//! The integration tests, one binary (one link) for all: each file is a module.

// First, so that its `regressions!` macro is in scope in the modules below.
#[macro_use]
mod common;
mod equations_9_10;
mod paper_6_1;
mod properties;
