//! Virtual sensors (thesis A.1 §7, A.5 §3.2, A.6 §3): for an initial heading θ and a command
//! (v, ω), the evidence-grid cells the chair's footprint would sweep during an immediate full
//! stop — the system's reaction time at (v, ω), then braking at the chair's deceleration
//! limits. A command is safe when no occupied cell blocks it.
//!
//! Two stages, so a check is both fast and exact:
//! - [`table`]: one precomputed sensor per (heading, v, ω) bucket, in grid cells relative to
//!   the chair's cell, as row spans — a superset: every cell that could come within the margin
//!   for any heading, speed and chair position inside the bucket. A check scans its bytes.
//! - [`exact`]: the occupied cells it finds are decided exactly, for the chair's actual pose
//!   and command, each cell as its square. The table's rim (5–7 cm of bucket slack) therefore
//!   never traps a chair standing beside a wall: whatever motion takes it away stays free.
//!
//! [`cache`] keeps the table on disk between starts.

pub mod cache;
pub mod exact;
mod sweep;
pub mod table;

pub use exact::ConvexFootprint;
pub use sweep::StopFigures;
pub use table::{Check, CheckScratch, GridView, SensorConfig, Span, VirtualSensorTable};

#[cfg(test)]
mod tests;
