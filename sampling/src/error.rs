//! Errors of the design-of-experiments crate.

use thiserror::Error;

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, SamplingError>;

/// Everything that can go wrong when building a design of experiments.
///
/// Every variant names the offending input so that a caller can report it as is.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SamplingError {
    /// A domain was given no axis at all.
    #[error("a domain needs at least one axis, got none")]
    EmptyDomain,

    /// The number of names differs from the number of bounds.
    #[error("domain has {bounds} bounds but {names} names")]
    NameCountMismatch {
        /// Number of `(lower, upper)` pairs.
        bounds: usize,
        /// Number of axis names.
        names: usize,
    },

    /// An axis name is empty or used twice.
    #[error("domain axis {axis}: name {name:?} is empty or already used")]
    InvalidName {
        /// Index of the axis.
        axis: usize,
        /// The name given.
        name: String,
    },

    /// Bounds that are not finite or not strictly increasing.
    #[error(
        "domain axis {axis} ({name}): bounds [{lower}, {upper}] must be finite with lower < upper"
    )]
    InvalidBounds {
        /// Index of the axis.
        axis: usize,
        /// Name of the axis.
        name: String,
        /// Lower bound given.
        lower: f64,
        /// Upper bound given.
        upper: f64,
    },

    /// An axis index past the domain's dimension.
    #[error("axis {axis} does not exist in a {dim}-dimensional domain")]
    AxisOutOfRange {
        /// Axis requested.
        axis: usize,
        /// Dimension of the domain.
        dim: usize,
    },

    /// A cut position that is not finite, not strictly inside the axis range, or not
    /// strictly greater than the previous cut.
    #[error(
        "cut {index} at {cut} on axis {axis} ({name}) must be finite, inside ({lower}, {upper}) \
         and greater than the previous cut"
    )]
    InvalidCut {
        /// Axis being split.
        axis: usize,
        /// Name of that axis.
        name: String,
        /// Position of the cut in the list.
        index: usize,
        /// The cut value.
        cut: f64,
        /// Lower bound of the axis.
        lower: f64,
        /// Upper bound of the axis.
        upper: f64,
    },

    /// A count (points, dimension, iterations, ...) below its minimum.
    #[error("{what} must be at least {min}, got {got}")]
    TooFew {
        /// What was counted.
        what: &'static str,
        /// Smallest allowed value.
        min: usize,
        /// Value given.
        got: usize,
    },

    /// A dimension too large for an exhaustive construction (2^d vertices).
    #[error("{what}: dimension {dim} exceeds the supported maximum {max}")]
    TooManyDimensions {
        /// What was being built.
        what: &'static str,
        /// Dimension given.
        dim: usize,
        /// Largest supported dimension.
        max: usize,
    },

    /// A distribution's parameters are unusable (lengths, non-finite values, a covariance that
    /// is not symmetric positive semi-definite).
    #[error("{name}: {reason}")]
    BadDistribution {
        /// Which parameter (`covariance`, `sigma`).
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A real-valued parameter outside its admissible range.
    #[error("parameter {name} = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// Admissible range, in words.
        expected: &'static str,
    },

    /// A point whose number of coordinates differs from the expected dimension.
    #[error("{what}: point {index} has {got} coordinates, expected {expected}")]
    DimensionMismatch {
        /// Which set of points.
        what: &'static str,
        /// Index of the point in its set.
        index: usize,
        /// Expected number of coordinates.
        expected: usize,
        /// Number of coordinates found.
        got: usize,
    },

    /// A coordinate that is NaN or infinite.
    #[error("{what}: point {index}, coordinate {axis} is not finite ({value})")]
    NonFinite {
        /// Which set of points.
        what: &'static str,
        /// Index of the point.
        index: usize,
        /// Axis of the coordinate.
        axis: usize,
        /// The value found.
        value: f64,
    },

    /// A coordinate outside the unit interval where unit-cube points are required.
    #[error("{what}: point {index}, coordinate {axis} = {value} lies outside [0, 1]")]
    OutsideUnitCube {
        /// Which set of points.
        what: &'static str,
        /// Index of the point.
        index: usize,
        /// Axis of the coordinate.
        axis: usize,
        /// The value found.
        value: f64,
    },

    /// Random test points could not all be placed under the distance constraints.
    #[error(
        "placed only {placed} of {requested} test points after {attempts} attempts; \
         lower min_distance or margin, or raise max_attempts"
    )]
    TestPointsExhausted {
        /// Points placed.
        placed: usize,
        /// Points requested.
        requested: usize,
        /// Candidates drawn.
        attempts: usize,
    },

    /// Two coinciding points of different kinds when merging parts (for instance a test
    /// point of one part on a design point of another).
    #[error("point {index} of part {part} ({kind}) coincides with point id {id} of kind {other}")]
    ConflictingKinds {
        /// Part of the later point.
        part: usize,
        /// Index of the later point within its part.
        index: usize,
        /// Kind of the later point.
        kind: &'static str,
        /// Id of the earlier point in the merged design.
        id: usize,
        /// Kind of the earlier point.
        other: &'static str,
    },

    /// A string that names no kind of Latin hypercube.
    #[error(
        "unknown LHS kind {0:?}: expected \"random\", \"centred\", \"maximin\", \"ese\" or \"ese-cl2\""
    )]
    UnknownLhsKind(String),

    /// A string that names no point kind.
    #[error("unknown point kind {0:?}: expected \"lhs\", \"vertex\" or \"test\"")]
    UnknownKind(String),
}
