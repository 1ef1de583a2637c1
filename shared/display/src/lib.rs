//! The chair's display (issue 15 item 8): a web page served by the non-critical `display`
//! process — the local map turned with the chair, the offered routes by their ICAO names and
//! the places they lead to, the highlighted and the chosen route, the gaze target, the BCI's
//! newest command, the safety layer's verdict and the supervisor's state, updated live.
//!
//! `screen` builds each frame from the set's topics (pure, the clock passed in); `server`
//! serves the page and pushes the frames beside the loop; `process` declares the process.
//! The display only reads: nothing it does, or fails to do, reaches the wheels.

pub mod process;
pub mod screen;
pub mod server;

pub use process::{DisplayParams, DisplayState};
pub use screen::{Screen, ScreenBuilder, ScreenInputs};
pub use server::DisplayServer;
