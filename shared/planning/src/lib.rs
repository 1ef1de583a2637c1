//! The Cubic Bezier Curve Path Planner (CBCPP, thesis chapter 4, A.5 §5.2): candidate paths
//! are cubic Bezier curves from the chair's pose to the goal pose (eq. 4.1), with the free
//! control points on the start and goal heading lines (eq. 4.2); the first parameter λ at which
//! the footprint, placed tangentially on a curve, meets an obstacle is found on the distance
//! grid (§4.2.3); the chosen curve gets its speed profile (eq. 4.3). Work in progress towards
//! issue 4: the extended search space, cost-ordered search and the planning process are to come.

mod bezier;
mod collision;
mod profile;
mod search;

pub use bezier::CubicBezier;
pub use collision::{first_collision, first_collision_naive, ContourChecker, DistanceField};
pub use profile::{speed_profile, ProfileLimits, TrajectorySample};
pub use search::{candidate_curves, Direction, SearchSpace};
