//! The studies behind the figures and the numerical validation, apart from the FMU's library so
//! that the shipped binary links only what the FMU needs: parameter axes and the one grid loop
//! ([`axis`]), stability maps and root loci ([`maps`], [`cli`]) and simulated verdicts over
//! parameter grids ([`sweep`]), in parallel with rayon.

pub mod axis;
pub mod cli;
pub mod maps;
pub mod sweep;
