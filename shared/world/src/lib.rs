//! Simulated worlds for the chair: occupancy maps loaded from ROS `map_server` files
//! (YAML + PGM/PNG) or built in (an office floor; the narrow-door scene of thesis Fig. 4.1),
//! laser ray casting, collision/clearance of the chair's footprint against the world, and the
//! scenarios that are run in them (`scenario`: world, start pose, scripted user, goals, faults).

pub mod building;
mod builtin;
pub mod fits;
pub mod generated;
mod map;
mod ros;
pub mod scenario;

pub use building::{building_doors, BuildingDoor};
pub use builtin::{builtin_world, office_door_centres, BUILTIN_WORLDS};
pub use fits::fits;
pub use generated::{ClutterWorld, DoorSide, DoorWorld};
pub use map::{Footprint, OccupancyMap, ScanView};
pub use ros::{load_ros_map, MapError};
