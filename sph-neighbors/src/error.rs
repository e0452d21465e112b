//! Errors of the neighbour search.

use thiserror::Error;

/// Why a neighbour structure could not be built from the given particles.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum NeighborError {
    /// A position component is NaN or infinite.
    #[error("particle {index} has a non-finite position {position}; positions must be finite numbers")]
    NonFinitePosition {
        /// The particle's index.
        index: usize,
        /// Its position, formatted.
        position: String,
    },
    /// A position lies outside the domain.
    #[error("particle {index} at {position} lies outside the domain [{lo}, {hi}]")]
    OutsideDomain {
        /// The particle's index.
        index: usize,
        /// Its position, formatted.
        position: String,
        /// The domain's lower corner, formatted.
        lo: String,
        /// The domain's upper corner, formatted.
        hi: String,
    },
    /// The search radius is not a positive finite number.
    #[error("search radius {radius} must be finite and > 0")]
    BadRadius {
        /// The offending radius.
        radius: f64,
    },
    /// A periodic axis is too short for the search radius (minimum image needs `r < L/2`).
    #[error("periodic axis {axis} has period {period}, but the search radius {radius} must be below half of it")]
    PeriodTooShort {
        /// The axis (0 = x).
        axis: usize,
        /// Its period `L = hi − lo`.
        period: f64,
        /// The search radius.
        radius: f64,
    },
    /// The domain's corners are not ordered or not finite.
    #[error("domain lower corner {lo} must be finite and strictly below the upper corner {hi} on every axis")]
    BadDomain {
        /// Lower corner, formatted.
        lo: String,
        /// Upper corner, formatted.
        hi: String,
    },
    /// `ids` does not have one entry per particle.
    #[error("{ids} ordering keys (ids) given for {particles} particles")]
    IdsLength {
        /// Number of ids.
        ids: usize,
        /// Number of particles.
        particles: usize,
    },
    /// More particles than a `u32` index can address.
    #[error("{0} particles exceed the u32 index range of the neighbour lists")]
    TooManyParticles(usize),
    /// A parameter of a strategy is invalid.
    #[error("{0}")]
    BadParameter(String),
}
