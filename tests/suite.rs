//! The integration tests of mecomap as one binary (`cargo test --test suite`); each module is
//! one file of `tests/`. Run one group with a filter, e.g. `cargo test --test suite val_aero`.

/// Reference problems shared with the unit tests and the solver benchmark (benches/solver.rs).
mod fixtures {
    pub mod hs;
    pub mod ocp_examples;
}

mod architecture;
mod bad_input;
mod batch;
mod batch_polish;
mod cli_fit_parquet;
mod cli_fit_query;
mod cli_fqa;
mod cli_solve;
mod dispersion;
mod dynamics_jacobian;
mod fuzz;
mod readme_examples;
mod recovery_checks;
mod recovery_drl;
mod recovery_rtls;
mod recovery_warm;
mod report;
mod study_fit;
mod study_polish;
mod study_run;
mod val_aero;
mod val_atmosphere;
mod val_earth;
mod val_integrators;
mod val_ipm;
mod val_landing;
mod val_nlp;
mod val_ocp;
mod val_propagate;
mod val_surrogate;
mod val_vehicle;
mod val_verify;
mod write_failure;
