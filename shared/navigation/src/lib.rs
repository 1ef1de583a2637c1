//! Autonomous navigation as processes: `planning` plans a trajectory to the goal on the
//! distance grid (the CBCPP of thesis chapter 4, or the DWA and ND baselines), `control`
//! arbitrates between the user and the trajectory and tracks it (eq. 4.4, 4.5).

pub mod control;
pub mod planning;
pub mod recovery;
