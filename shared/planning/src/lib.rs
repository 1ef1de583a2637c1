//! The Cubic Bezier Curve Path Planner (CBCPP, thesis chapter 4, A.5 §5.2): candidate paths
//! are cubic Bezier curves from the chair's pose to the goal pose (eq. 4.1), with the free
//! control points on the start and goal heading lines (eq. 4.2); the first parameter λ at which
//! the footprint, placed tangentially on a curve, meets an obstacle is found on the distance
//! grid (§4.2.3); the chosen curve gets its speed profile (eq. 4.3). [`Planner`] runs one
//! planning cycle: basic and extended search space (A.5 eq. 7), cost-ordered search.

mod bezier;
mod collision;
mod dwa;
mod field;
mod manoeuvre;
mod nd;
mod planner;
mod profile;
mod search;

pub use bezier::CubicBezier;
pub use collision::{
    curve_is_free, first_collision, first_collision_naive, ContourChecker, DistanceField, Inflated,
    Squares,
};
pub use dwa::{arc_pose, dwa_command, DwaConfig};
pub use field::MillimetreGrid;
pub use manoeuvre::{
    poses_are_free, Manoeuvre, ManoeuvreConfig, ManoeuvrePlanner, ManoeuvrePose, ManoeuvreSegment,
    ManoeuvreStats, Motion,
};
pub use nd::{nd_command, NdConfig, NdSituation};
pub use planner::{ExtendedSpace, Plan, PlanStats, Planner, PlannerConfig};
pub use profile::{
    poses_profile_into, speed_profile, travel_time, turn_profile_into, ProfileLimits, StopSweep,
    TrajectorySample,
};
pub use search::{candidate_curves, Direction, SearchSpace};

/// A world map as a distance field, for the tests of the planners.
#[cfg(test)]
mod test_world {
    pub struct World(pub rolland_world::OccupancyMap);

    impl crate::DistanceField for World {
        fn resolution(&self) -> f64 {
            self.0.resolution
        }
        fn distance(&self, x: f64, y: f64) -> f64 {
            self.0.distance_at(x, y)
        }
    }
}
