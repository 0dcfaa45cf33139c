//! The integration test suite, one binary: every file of `tests/suite/` is a module, so the
//! suite links once and shares one set of generic instantiations instead of building 42
//! binaries (see docs/benchmarks.md, "Build time of the quickstart"). Run one part with
//! `cargo test --test suite <module>::`, e.g. `cargo test --test suite adaptive::`.
//!
//! The suite's global allocator counts allocations per thread (`counting`), so the tests that
//! check "no allocation per step" (`alloc`, `cascade`, `profile_alloc`, `response_alloc`) run
//! beside the others. Only the MPI entry points (`tests/mpi.rs`, its own `main`) are a binary
//! of their own.

mod common;
mod common_props;
mod counting;

mod adaptive;
mod alloc;
mod bad_input;
mod cascade;
mod comfort_filters;
mod comfort_indices;
mod comfort_nmv;
mod covariance;
mod discretize;
mod distributed_mc;
mod doc_math;
mod drift_rate;
mod errors;
mod excitation;
mod excitation_rail;
mod interop;
mod layers;
mod lyapunov;
mod mean;
mod mechanical;
mod monte_carlo;
mod monte_carlo_paper;
mod multi_point;
mod outputs;
mod paper;
mod positivity;
mod positivity_onset;
mod profile_alloc;
mod properties;
mod properties_kernels;
mod quarter_car;
mod rail_vehicle;
mod response;
mod response_alloc;
mod response_envelope;
mod response_extreme_scales;
mod response_far_levels;
mod response_frozen;
mod response_mc;
mod response_recorder;
mod road;
mod scaling;
mod schur;
mod stale_cache;
mod sweep;
mod time;
mod time_resolution;
mod vehicle;
