//! Monte Carlo localisation of the chair on a floor plan (thesis A.1 §6.2; AMCL — Fox 2003,
//! Thrun et al. *Probabilistic Robotics* ch. 8 — is the reference users know):
//!
//! - *Prediction*: the odometry motion model (rotation, translation, rotation, each with noise
//!   growing with the motion; driving backwards counted as such, not as a half turn).
//! - *Correction*: a likelihood field from the map's distance grid: each beam's end point
//!   scores `z_hit · exp(−d² / 2σ²) + z_rand / range_max` (d: its distance to the nearest
//!   wall); a particle's weight is `1 + Σ p³` over the beams of both scanners, as AMCL does,
//!   which keeps one bad beam from zeroing a good pose.
//! - *Resampling*: low variance, the number of particles set by KLD sampling (enough for the
//!   bins the particles occupy), and random particles on the free floor in the share
//!   `1 − w_fast / w_slow` (augmented MCL): when the scans stop fitting, the filter looks
//!   elsewhere — that is what recovers a kidnapped chair.
//!
//! No I/O, the random source seeded: a run is reproducible.

mod field;
mod filter;
pub mod process;

pub use field::LikelihoodField;
pub use filter::{Estimate, Mcl, MclParams, ScanView};
pub use process::{
    map_to_odom, odom_to_map, LocalisationInputs, LocalisationParams, LocalisationState,
};
