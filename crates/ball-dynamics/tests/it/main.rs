//! The integration tests, one binary (one link) for all: each file is a module.

mod bounce;
mod common;
mod cross_check;
mod deepmind_serves;
mod events;
mod exact;
mod hybrid;
mod paper_6_1;
mod properties;
mod validation;
