//! Design of experiments for computer experiments: Latin hypercubes (random, centred,
//! maximin, ESE-optimised), hypercube vertices, random held-out test points, domains split
//! into parts along an axis, and space-filling metrics. Seeded and deterministic; knows
//! nothing of the model being sampled.
//!
//! # Designs
//! * Latin hypercube sampling (McKay, Beckman & Conover 1979, Technometrics 21, 239–245):
//!   n points, on every axis one per stratum [j/n, (j+1)/n); jittered or centred — see
//!   [`Lhs`] and [`LhsKind`].
//! * Maximin / φ_p designs (Morris & Mitchell 1995, J. Stat. Plan. Inference 43, 381–402):
//!   the LHS whose φ_p = (Σ_{i<j} d_ij^(−p))^(1/p) is smallest, found by simulated
//!   annealing over exchanges within columns ([`LhsKind::Maximin`]).
//! * ESE designs (Jin, Chen & Sudjianto 2005, J. Stat. Plan. Inference 134, 268–287):
//!   the enhanced stochastic evolutionary algorithm with O(n) criterion updates, for φ_p or
//!   the centred L2 discrepancy ([`LhsKind::Ese`], [`EseParams`]).
//! * Vertices: the 2^d corners of a box ([`vertices`]); test points: uniform, rejection
//!   sampled away from the design ([`TestPoints`], [`random_points`]).
//! * Splits: a box cut along one axis into parts sharing faces ([`split_along`]); a
//!   [`Design`] holds per-part LHS, vertices and test points merged into one list in which
//!   shared vertices appear once and name all their parts.
//!
//! # Normal distribution
//! Φ, seeded multivariate normal draws, Wilson score intervals and percentiles for Monte-Carlo
//! dispersion studies — see [`normal`].
//!
//! # Metrics
//! Centred L2 discrepancy (Hickernell 1998, Math. Comp. 67, 299–322), minimum distance and
//! φ_p — see [`metrics`].
//!
//! # Units and determinism
//! [`Lhs::build`] and the metrics work in the unit cube [0, 1]^d; [`Domain`] maps to and
//! from physical units. Every random draw comes from `rand_chacha::ChaCha8Rng::seed_from_u64`,
//! so a seed fixes every design bit for bit.
//!
//! ```
//! use mecomap_sampling::{Design, DesignSpec, Domain, PointKind};
//! let domain = Domain::new(["a", "b", "c"], vec![(0.0, 1.0), (10.0, 20.0), (-5.0, 5.0)])?;
//! let spec = DesignSpec::new(20, 5).seed(1);
//! let design = Design::generate_split(&domain, 1, &[15.0], &spec)?;
//! assert_eq!(design.listed_len(), 2 * (20 + 8 + 5));
//! assert_eq!(design.shared_ids().len(), 4);
//! assert_eq!(design.count(PointKind::Vertex), 12);
//! # Ok::<(), mecomap_sampling::SamplingError>(())
//! ```
#![warn(missing_docs)]

pub mod design;
pub mod domain;
pub mod error;
pub mod lhs;
pub mod metrics;
pub mod normal;
mod optimise;
pub mod test_points;

pub use design::{sub_seed, Design, DesignPoint, DesignSpec, PartDesign, PointKind, DEDUP_TOL};
pub use domain::{split_along, vertices, Domain, MAX_VERTEX_DIM};
pub use error::{Result, SamplingError};
pub use lhs::{Criterion, EseParams, Lhs, LhsKind, LhsReport, MaximinParams};
pub use metrics::{
    centred_l2_discrepancy, centred_l2_discrepancy_squared, is_latin_hypercube, min_distance,
    phi_p, rms_nearest_neighbour_distance,
};
pub use test_points::{random_points, TestPoints};
