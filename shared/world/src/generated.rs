//! Worlds generated from a few numbers in the scenario, for benchmarks that sweep geometry:
//! a corridor with a door in one of its walls (thesis Fig. 4.1 at any size) and a room with
//! seeded clutter between its two free ends.
//!
//! ```toml
//! [world.door]            # a corridor along +x, y ∈ [0, corridor_m]
//! door_m = 0.9
//! corridor_m = 1.3
//! side = "right"          # the wall the door is in, seen driving along +x ("left": y = corridor_m)
//! door_x_m = 2.0          # where the door's near jamb is (default 2)
//! dead_end_x_m = 5.0      # optional: a wall closing the corridor there
//! [world.clutter]         # a room x ∈ [0, length_m], y ∈ [0, width_m]
//! seed = 7
//! boxes = 6               # 0.3–0.8 m boxes
//! legs = 10               # 5 cm table legs
//! length_m = 10.0
//! width_m = 5.0           # clutter only in x ∈ [2, length_m − 2]
//! ```

use crate::OccupancyMap;
use serde::Deserialize;

const RES: f64 = 0.025;
const WALL: f64 = 0.10;
/// Depth of the room behind the door, m.
const ROOM_DEPTH: f64 = 3.5;

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum DoorSide {
    /// The corridor's wall at y = 0 (the thesis's scene).
    #[default]
    Right,
    /// The wall at y = corridor_m.
    Left,
}

/// A corridor with a door off it.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DoorWorld {
    pub door_m: f64,
    pub corridor_m: f64,
    #[serde(default)]
    pub side: DoorSide,
    #[serde(default = "two")]
    pub door_x_m: f64,
    #[serde(default)]
    pub dead_end_x_m: Option<f64>,
}

fn two() -> f64 {
    2.0
}

impl DoorWorld {
    /// The field and message of the first value out of range.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let within = |name, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err((name, format!("{v} outside [{lo}, {hi}] m")))
            }
        };
        within("door_m", self.door_m, 0.3, 5.0)?;
        within("corridor_m", self.corridor_m, 0.5, 10.0)?;
        within("door_x_m", self.door_x_m, -50.0, 50.0)?;
        if let Some(x) = self.dead_end_x_m {
            within("dead_end_x_m", x, -50.0, 50.0)?;
        }
        Ok(())
    }

    /// The y of the door's wall face on the corridor side, and the sign pointing into the room.
    pub fn wall(&self) -> (f64, f64) {
        match self.side {
            DoorSide::Right => (0.0, -1.0),
            DoorSide::Left => (self.corridor_m, 1.0),
        }
    }

    /// The door's centre on the corridor face of its wall, (x, y).
    pub fn door_centre(&self) -> [f64; 2] {
        [self.door_x_m + self.door_m / 2.0, self.wall().0]
    }

    pub fn map(&self) -> OccupancyMap {
        let c = self.corridor_m;
        let (x0, x1) = (self.door_x_m - 6.0, self.door_x_m + self.door_m + 4.0);
        let (y0, y1) = (-ROOM_DEPTH - WALL, c + ROOM_DEPTH + WALL);
        let mut m = OccupancyMap::new(
            ((x1 - x0) / RES).round() as usize,
            ((y1 - y0) / RES).round() as usize,
            RES,
            x0,
            y0,
        );
        // The corridor's walls; outside them solid, except the room behind the door.
        m.fill_rect(x0, y0, x1, 0.0);
        m.fill_rect(x0, c, x1, y1);
        let (room_lo, room_hi) = match self.side {
            DoorSide::Right => (-ROOM_DEPTH, -WALL),
            DoorSide::Left => (c + WALL, c + ROOM_DEPTH),
        };
        m.clear_rect(x0 + WALL, room_lo, x1 - WALL, room_hi);
        let (face, into) = self.wall();
        let (d0, d1) = (face, face + into * WALL);
        m.clear_rect(
            self.door_x_m,
            d0.min(d1),
            self.door_x_m + self.door_m,
            d0.max(d1),
        );
        // The corridor's own ends, and the dead end if asked for.
        m.fill_rect(x0, 0.0, x0 + WALL, c);
        m.fill_rect(x1 - WALL, 0.0, x1, c);
        if let Some(x) = self.dead_end_x_m {
            m.fill_rect(x, 0.0, x + WALL, c);
        }
        m.finish()
    }
}

/// A walled room with seeded clutter in its middle.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClutterWorld {
    pub seed: u64,
    pub boxes: u32,
    pub legs: u32,
    #[serde(default = "ten")]
    pub length_m: f64,
    #[serde(default = "five")]
    pub width_m: f64,
}

fn ten() -> f64 {
    10.0
}
fn five() -> f64 {
    5.0
}

/// Free ends of a clutter room: nothing is placed within this of x = 0 or x = length, m.
pub const CLUTTER_FREE_END_M: f64 = 2.0;

impl ClutterWorld {
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.length_m.is_finite() && (5.0..=100.0).contains(&self.length_m)) {
            return Err(("length_m", format!("{} outside [5, 100] m", self.length_m)));
        }
        if !(self.width_m.is_finite() && (2.0..=100.0).contains(&self.width_m)) {
            return Err(("width_m", format!("{} outside [2, 100] m", self.width_m)));
        }
        if self.boxes + self.legs > 1000 {
            return Err(("boxes", "boxes + legs: at most 1000".into()));
        }
        Ok(())
    }

    pub fn map(&self) -> OccupancyMap {
        let (l, w) = (self.length_m, self.width_m);
        let mut m = OccupancyMap::new((l / RES) as usize, (w / RES) as usize, RES, 0.0, 0.0);
        m.fill_rect(0.0, 0.0, l, WALL);
        m.fill_rect(0.0, w - WALL, l, w);
        m.fill_rect(0.0, 0.0, WALL, w);
        m.fill_rect(l - WALL, 0.0, l, w);
        // splitmix64: the same clutter for a seed on every build, without an RNG crate.
        let mut s = self.seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut next = || {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64
        };
        let (xa, xb) = (CLUTTER_FREE_END_M, l - CLUTTER_FREE_END_M);
        for k in 0..self.boxes + self.legs {
            let (bw, bh) = if k < self.boxes {
                (0.3 + 0.5 * next(), 0.3 + 0.5 * next())
            } else {
                (0.05, 0.05)
            };
            let x = xa + next() * (xb - xa - bw).max(0.0);
            let y = WALL + next() * (w - 2.0 * WALL - bh).max(0.0);
            m.fill_rect(x, y, x + bw, y + bh);
        }
        m.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_door_world_has_its_door_where_asked_on_either_side() {
        for side in [DoorSide::Right, DoorSide::Left] {
            let d = DoorWorld {
                door_m: 0.9,
                corridor_m: 1.3,
                side,
                door_x_m: 2.0,
                dead_end_x_m: Some(5.0),
            };
            let m = d.map();
            let (face, into) = d.wall();
            let in_wall = face + into * WALL / 2.0;
            assert!(m.is_occupied(1.95, in_wall) && m.is_occupied(2.95, in_wall));
            assert!(!m.is_occupied(2.05, in_wall) && !m.is_occupied(2.85, in_wall));
            // The room behind, the corridor, the other wall, the dead end.
            assert!(!m.is_occupied(2.5, face + into * 1.0));
            assert!(!m.is_occupied(0.0, 0.65));
            assert!(m.is_occupied(2.5, face - into * (1.3 + WALL / 2.0)));
            assert!(m.is_occupied(5.05, 0.65) && !m.is_occupied(4.9, 0.65));
        }
        assert!(DoorWorld {
            door_m: f64::NAN,
            corridor_m: 1.3,
            side: DoorSide::Right,
            door_x_m: 2.0,
            dead_end_x_m: None
        }
        .check()
        .is_err());
    }

    #[test]
    fn clutter_is_seeded_and_leaves_both_ends_free() {
        let c = |seed| ClutterWorld {
            seed,
            boxes: 6,
            legs: 10,
            length_m: 10.0,
            width_m: 5.0,
        };
        let (a, b, a2) = (c(1).map(), c(2).map(), c(1).map());
        let occ = |m: &OccupancyMap| m.occupied_cells().collect::<Vec<_>>();
        assert_eq!(occ(&a), occ(&a2));
        assert_ne!(occ(&a), occ(&b));
        for m in [&a, &b] {
            for (x, y) in [(1.0, 2.5), (9.0, 2.5), (1.9, 0.3), (8.1, 4.6)] {
                assert!(!m.is_occupied(x, y), "({x}, {y})");
            }
        }
        // Something was placed in the middle.
        let middle = occ(&a)
            .iter()
            .filter(|&&(c, r)| (90..310).contains(&c) && (5..195).contains(&r))
            .count();
        assert!(middle > 100, "{middle}");
    }
}
