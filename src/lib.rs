//! # mecomap
//!
//! Performance maps and feasibility regions for the recovery of a reusable rocket first stage
//! by vertical propulsive landing — returning to the launch site (RTLS) or landing downrange on a
//! barge (DRL) — over a domain of Main-Engine-Cut-Off (MECO) conditions (Guadagnini, De Zaiacomo
//! & Lavagna, *Aerospace* 2024, 11, 35).
//!
//! The library is organised along the pipeline:
//! [`config`] → models ([`earth`], [`atmosphere`], [`vehicle`], [`aero`]) → [`dynamics`] →
//! integrators → the optimal-control problems → batch → surrogate → maps. The binary `mecomap`
//! is a thin command-line layer over it ([`cli`]).

#![warn(missing_docs)]

// The test fixtures of tests/fixtures/, included by the unit tests, name the crate `mecomap`.
#[cfg(test)]
extern crate self as mecomap;

pub mod aero;
pub mod atmosphere;
pub mod autodiff;
pub mod batch;
pub mod cli;
pub mod config;
pub mod dynamics;
pub mod earth;
pub mod integrators;
pub mod meco;
pub mod nlp;
pub mod ocp;
pub mod propagate;
pub mod recovery;
pub mod report;
pub mod study;
pub mod surrogate;
pub mod table;
pub mod vehicle;
pub mod verify;
