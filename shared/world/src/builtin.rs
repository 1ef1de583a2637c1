//! Built-in worlds, so the demo runs with no files.

use crate::OccupancyMap;

pub const BUILTIN_WORLDS: &[&str] = &[
    "office",
    "clutter",
    "narrow_door",
    "narrow_door_2",
    "narrow_door_3",
    "narrow_door_4",
    "lab_course",
    "building",
];

const RES: f64 = 0.025;
const WALL: f64 = 0.10;

/// A built-in world by name, or `None`.
pub fn builtin_world(name: &str) -> Option<OccupancyMap> {
    match name {
        "office" => Some(office()),
        "clutter" => Some(clutter()),
        // Thesis Table 4.1, runs 1–4: (door width env_2, corridor width env_3).
        "narrow_door" => Some(narrow_door(1.0, 1.5)),
        "narrow_door_2" => Some(narrow_door(1.5, 1.5)),
        "narrow_door_3" => Some(narrow_door(1.0, 2.3)),
        "narrow_door_4" => Some(narrow_door(1.5, 2.3)),
        "lab_course" => Some(lab_course()),
        "building" => Some(crate::building::building()),
        _ => None,
    }
}

/// A `w` × `h` map at (x0, y0) with walls all round.
fn walled_room(x0: f64, y0: f64, w: f64, h: f64) -> OccupancyMap {
    let mut m = OccupancyMap::new((w / RES) as usize, (h / RES) as usize, RES, x0, y0);
    let (x1, y1) = (x0 + w, y0 + h);
    m.fill_rect(x0, y0, x1, y0 + WALL);
    m.fill_rect(x0, y1 - WALL, x1, y1);
    m.fill_rect(x0, y0, x0 + WALL, y1);
    m.fill_rect(x1 - WALL, y0, x1, y1);
    m
}

/// The office's north doors: widths, each 2.5 m into its 6 m room.
const OFFICE_NORTH_DOORS_M: [f64; 4] = [0.80, 0.90, 1.00, 0.85];
/// The office's south doors: widths, each 3.5 m into its 8 m room.
const OFFICE_SOUTH_DOORS_M: [f64; 3] = [1.00, 0.80, 0.90];

/// The centres of the office's doors on its corridor's centre line (y = 6), west to east
/// along each wall: where the corridor's Voronoi graph has a junction.
pub fn office_door_centres() -> Vec<[f64; 2]> {
    let north = OFFICE_NORTH_DOORS_M
        .iter()
        .enumerate()
        .map(|(i, w)| [6.0 * i as f64 + 2.5 + w / 2.0, 6.0]);
    let south = OFFICE_SOUTH_DOORS_M
        .iter()
        .enumerate()
        .map(|(i, w)| [8.0 * i as f64 + 3.5 + w / 2.0, 6.0]);
    north.chain(south).collect()
}

/// An office floor, 24 m × 12 m: a 2 m corridor along x at y ∈ [5, 7], four rooms to the
/// north and three to the south, doors 0.80–1.00 m wide, desks, cabinets and a column.
fn office() -> OccupancyMap {
    let (w, h) = (24.0, 12.0);
    let mut m = walled_room(0.0, 0.0, w, h);
    // Corridor walls.
    m.fill_rect(0.0, 5.0 - WALL, w, 5.0);
    m.fill_rect(0.0, 7.0, w, 7.0 + WALL);
    // North rooms: x ∈ [0,6), [6,12), [12,18), [18,24); doors in the corridor wall.
    for (i, door_w) in OFFICE_NORTH_DOORS_M.iter().enumerate() {
        let x0 = 6.0 * i as f64;
        if i > 0 {
            m.fill_rect(x0 - WALL / 2.0, 7.0, x0 + WALL / 2.0, h);
        }
        let dx = x0 + 2.5;
        m.clear_rect(dx, 7.0, dx + door_w, 7.0 + WALL);
        // A desk against the far wall and a cabinet.
        m.fill_rect(x0 + 1.0, 10.9, x0 + 2.6, 11.9);
        m.fill_rect(x0 + 4.6, 8.0, x0 + 5.4, 8.5);
    }
    // South rooms: x ∈ [0,8), [8,16), [16,24).
    for (i, door_w) in OFFICE_SOUTH_DOORS_M.iter().enumerate() {
        let x0 = 8.0 * i as f64;
        if i > 0 {
            m.fill_rect(x0 - WALL / 2.0, 0.0, x0 + WALL / 2.0, 5.0);
        }
        let dx = x0 + 3.5;
        m.clear_rect(dx, 5.0 - WALL, dx + door_w, 5.0);
        // A meeting table in the middle of the room.
        m.fill_rect(x0 + 2.5, 1.5, x0 + 5.0, 2.5);
    }
    // A column in the corridor's end bay and a bench against the north wall.
    m.fill_rect(21.8, 5.0, 22.2, 5.3);
    m.fill_rect(10.0, 6.65, 11.5, 7.0);
    m.finish()
}

/// The ≈ 25 m s-shaped course of the head-joystick experiments (thesis A.6 §6, A.7 §IV):
/// open space in a coffee-break area, a 2 m corridor straight for 13 m that turns right at
/// its end, and a narrow entrance (1.0 m) into the room beyond. 24 m × 8 m.
fn lab_course() -> OccupancyMap {
    let mut m = walled_room(0.0, 0.0, 24.0, 8.0);
    // The coffee area x ∈ [0, 7.5]: a table, a sofa along the north wall, a bin.
    m.fill_rect(2.6, 4.6, 3.6, 5.6);
    m.fill_rect(0.5, 7.2, 3.5, 7.9);
    m.fill_rect(6.6, 0.1, 7.0, 0.5);
    // Its east wall, open where the corridor y ∈ [3.5, 5.5] begins.
    m.fill_rect(7.5, 0.0, 7.5 + WALL, 3.5 - WALL);
    m.fill_rect(7.5, 5.5 + WALL, 7.5 + WALL, 8.0);
    // The corridor to x = 22.5, turning south at x ∈ [20.5, 22.5] down to y = 2; offices
    // north of it and a store south are solid.
    m.fill_rect(7.5, 5.5, 24.0, 8.0);
    m.fill_rect(7.5, 0.0, 20.5, 3.5);
    m.fill_rect(22.5, 2.0, 24.0, 5.5);
    // The end room y ∈ [0, 1.9] behind its wall, the 1.0 m entrance at x ∈ [21.0, 22.0].
    m.fill_rect(19.0, 1.9, 24.0, 2.0);
    m.clear_rect(21.0, 1.9, 22.0, 2.0);
    m.finish()
}

/// A cluttered room, 10 m × 8 m: boxes, columns and thin table legs scattered on a fixed
/// pattern, with a free area around (2, 4) to start from.
fn clutter() -> OccupancyMap {
    let (w, h) = (10.0, 8.0);
    let mut m = walled_room(0.0, 0.0, w, h);
    // A fixed pseudo-random layout (no RNG crate: the world must never change between builds).
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut placed = 0;
    while placed < 22 {
        let (x, y) = (0.5 + next() * 9.0, 0.5 + next() * 7.0);
        if (x - 2.0).abs() < 1.5 && (y - 4.0).abs() < 1.2 {
            continue; // keep the start area free
        }
        let kind = next();
        if kind < 0.5 {
            let (bw, bh) = (0.3 + next() * 0.9, 0.3 + next() * 0.9);
            m.fill_rect(x, y, (x + bw).min(w), (y + bh).min(h));
        } else if kind < 0.8 {
            m.fill_rect(x, y, x + 0.2, y + 0.2); // column
        } else {
            m.fill_rect(x, y, x + 0.05, y + 0.05); // table leg
        }
        placed += 1;
    }
    m.finish()
}

/// Thesis Fig. 4.1: a corridor of width `corridor` along x (y ∈ [0, corridor]), start at
/// (0, 0.75, 0); a door of width `door` in the corridor's south wall starting 2 m ahead of the
/// start; a room behind it holding the goal (2.5 or 2.75, −1.0, −90°).
fn narrow_door(door: f64, corridor: f64) -> OccupancyMap {
    let (x_min, y_min) = (-2.0, -3.5);
    let (w, h) = (9.0, corridor + 4.5);
    let mut m = walled_room(x_min, y_min, w, h);
    let x_max = x_min + w;
    // The corridor's north wall and the south wall with the door.
    m.fill_rect(x_min, corridor, x_max, corridor + WALL);
    m.fill_rect(x_min, -WALL, x_max, 0.0);
    m.clear_rect(2.0, -WALL, 2.0 + door, 0.0);
    m.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Footprint;

    fn chair() -> Footprint {
        Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.0125,
        )
    }

    #[test]
    fn office_corridor_is_free_and_doors_are_80_to_100_cm() {
        let m = office();
        let fp = chair();
        for x in [1.5, 6.0, 12.0, 18.0, 20.5] {
            assert!(
                !m.footprint_collides(&fp, x, 6.0, 0.0),
                "corridor blocked at x={x}"
            );
        }
        // Measure every door opening in the corridor walls by scanning along them.
        for wall_y in [7.0 + WALL / 2.0, 5.0 - WALL / 2.0] {
            let mut widths = vec![];
            let mut run = 0usize;
            let mut x = 0.0125;
            while x < 24.0 {
                if m.is_occupied(x, wall_y) {
                    if run > 0 {
                        widths.push(run as f64 * RES);
                    }
                    run = 0;
                } else {
                    run += 1;
                }
                x += RES;
            }
            assert!(!widths.is_empty());
            for w in widths {
                assert!((0.79..=1.01).contains(&w), "door {w} m");
            }
        }
    }

    #[test]
    fn narrow_door_scene_has_the_thesis_start_and_goal_free() {
        let fp = chair();
        for name in BUILTIN_WORLDS
            .iter()
            .filter(|n| n.starts_with("narrow_door"))
        {
            let m = builtin_world(name).unwrap();
            assert!(!m.footprint_collides(&fp, 0.0, 0.75, 0.0), "{name}: start");
            assert!(
                !m.footprint_collides(&fp, 2.5, -1.0, -std::f64::consts::FRAC_PI_2),
                "{name}: goal"
            );
            // The door is there: straight below the start is wall.
            assert!(m.is_occupied(0.0, -0.05));
            assert!(!m.is_occupied(2.4, -0.05));
        }
    }

    #[test]
    fn the_lab_course_has_its_corridor_and_narrow_entrance() {
        let fp = chair();
        let m = builtin_world("lab_course").unwrap();
        assert!(!m.footprint_collides(&fp, 1.5, 1.5, 0.0), "start");
        assert!(!m.footprint_collides(&fp, 14.0, 4.5, 0.0), "the corridor");
        assert!(
            !m.footprint_collides(&fp, 21.5, 1.0, -std::f64::consts::FRAC_PI_2),
            "the end"
        );
        // The corridor is 2 m wide, the entrance 1.0 m.
        assert!(m.is_occupied(14.0, 3.45) && m.is_occupied(14.0, 5.55));
        assert!(!m.is_occupied(14.0, 3.55) && !m.is_occupied(14.0, 5.45));
        assert!(m.is_occupied(20.95, 1.95) && m.is_occupied(22.05, 1.95));
        assert!(!m.is_occupied(21.05, 1.95) && !m.is_occupied(21.95, 1.95));
    }
}
