//! Simulated worlds for the chair: occupancy maps loaded from ROS `map_server` files
//! (YAML + PGM/PNG) or built in (an office floor; the narrow-door scene of thesis Fig. 4.1),
//! laser ray casting, and collision/clearance of the chair's footprint against the world.

mod builtin;
mod map;
mod ros;

pub use builtin::{builtin_world, BUILTIN_WORLDS};
pub use map::{Footprint, OccupancyMap};
pub use ros::{load_ros_map, MapError};
