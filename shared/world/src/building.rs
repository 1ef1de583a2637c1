//! The built-in building (the long run of thesis §4.2.4 needs one): 44 m × 32 m, a 2.4 m main
//! corridor east–west crossed by a 2.2 m corridor north–south, twelve offices along the main
//! corridor, and six larger rooms behind them (library, seminar room, cafeteria, workshop,
//! gym, store), two of them reached through a neighbour; doors 0.90–1.20 m; tables, shelves,
//! benches and a column. Its annotations (rooms, doors, places) are
//! `scenarios/maps/building.annotations.yaml`.

use crate::OccupancyMap;

const RES: f64 = 0.025;
const WALL: f64 = 0.10;
pub const BUILDING_W: f64 = 44.0;
pub const BUILDING_H: f64 = 32.0;
/// The main corridor (y) and the cross corridor (x), free span.
const MAIN: [f64; 2] = [14.0, 16.4];
const CROSS: [f64; 2] = [20.9, 23.1];

/// A door: which wall (`x` fixed at `at` for a wall along y, else `y` fixed), where along it
/// it starts, its width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildingDoor {
    pub name: &'static str,
    /// `true`: the door is in a wall along y (at x = `at`), else in a wall along x.
    pub in_x_wall: bool,
    /// The wall's near face.
    pub at: f64,
    pub from: f64,
    pub width: f64,
}

impl BuildingDoor {
    /// The door's centre, m.
    pub fn centre(&self) -> [f64; 2] {
        let mid = self.from + self.width / 2.0;
        match self.in_x_wall {
            true => [self.at + WALL / 2.0, mid],
            false => [mid, self.at + WALL / 2.0],
        }
    }
}

/// The offices along the main corridor: (x0 of the room, door width), north then south.
const NORTH_OFFICES: [(f64, f64); 6] = [
    (0.0, 0.9),
    (7.0, 1.0),
    (14.0, 1.1),
    (23.2, 1.2),
    (30.2, 0.9),
    (37.1, 1.0),
];
const SOUTH_OFFICES: [(f64, f64); 6] = [
    (0.0, 1.1),
    (7.0, 1.2),
    (14.0, 0.9),
    (23.2, 1.0),
    (30.2, 1.1),
    (37.1, 1.2),
];

/// Every door of the building, named as in its annotations.
pub fn building_doors() -> Vec<BuildingDoor> {
    const NORTH: [&str; 6] = [
        "door 1.01",
        "door 1.02",
        "door 1.03",
        "door 1.04",
        "door 1.05",
        "door 1.06",
    ];
    const SOUTH: [&str; 6] = [
        "door 0.01",
        "door 0.02",
        "door 0.03",
        "door 0.04",
        "door 0.05",
        "door 0.06",
    ];
    let office = |name, y, (x0, w): (f64, f64)| BuildingDoor {
        name,
        in_x_wall: false,
        at: y,
        from: x0 + 2.5,
        width: w,
    };
    let mut doors: Vec<BuildingDoor> = Vec::new();
    doors.extend(
        NORTH
            .iter()
            .zip(NORTH_OFFICES)
            .map(|(n, o)| office(n, MAIN[1], o)),
    );
    doors.extend(
        SOUTH
            .iter()
            .zip(SOUTH_OFFICES)
            .map(|(n, o)| office(n, MAIN[0] - WALL, o)),
    );
    let side = |name, at, from, width| BuildingDoor {
        name,
        in_x_wall: true,
        at,
        from,
        width,
    };
    doors.extend([
        side("door seminar", CROSS[0] - WALL, 27.0, 1.1),
        side("door library", 10.4, 27.5, 1.0),
        side("door cafeteria", CROSS[1], 26.0, 1.2),
        side("door workshop", CROSS[0] - WALL, 3.0, 1.0),
        side("door gym", CROSS[1], 3.0, 1.1),
        side("door store", 33.5, 2.5, 0.9),
    ]);
    doors
}

/// The building's map.
pub fn building() -> OccupancyMap {
    let (w, h) = (BUILDING_W, BUILDING_H);
    let mut m = OccupancyMap::new((w / RES) as usize, (h / RES) as usize, RES, 0.0, 0.0);
    // Outer walls.
    m.fill_rect(0.0, 0.0, w, WALL);
    m.fill_rect(0.0, h - WALL, w, h);
    m.fill_rect(0.0, 0.0, WALL, h);
    m.fill_rect(w - WALL, 0.0, w, h);
    corridor_walls(&mut m);
    room_walls(&mut m);
    for d in building_doors() {
        match d.in_x_wall {
            true => m.clear_rect(d.at, d.from, d.at + WALL, d.from + d.width),
            false => m.clear_rect(d.from, d.at, d.from + d.width, d.at + WALL),
        }
    }
    furniture(&mut m);
    m.finish()
}

fn corridor_walls(m: &mut OccupancyMap) {
    let (w, h) = (BUILDING_W, BUILDING_H);
    let (west, east) = (CROSS[0] - WALL, CROSS[1] + WALL);
    for (x0, x1) in [(0.0, west + WALL), (CROSS[1], w)] {
        m.fill_rect(x0, MAIN[0] - WALL, x1, MAIN[0]);
        m.fill_rect(x0, MAIN[1], x1, MAIN[1] + WALL);
    }
    for (y0, y1) in [(0.0, MAIN[0]), (MAIN[1], h)] {
        m.fill_rect(west, y0, CROSS[0], y1);
        m.fill_rect(CROSS[1], y0, east, y1);
    }
}

fn room_walls(m: &mut OccupancyMap) {
    let w = BUILDING_W;
    let (west, east) = (CROSS[0] - WALL, CROSS[1] + WALL);
    // North: offices y ∈ [16.5, 23.5], the rooms behind from 23.6.
    let north_back = 23.5;
    m.fill_rect(0.0, north_back, west, north_back + WALL);
    m.fill_rect(east, north_back, w, north_back + WALL);
    // South: offices y ∈ [7.0, 13.9], the rooms behind up to 6.9.
    let south_back = 6.9;
    m.fill_rect(0.0, south_back, west, south_back + WALL);
    m.fill_rect(east, south_back, w, south_back + WALL);
    for &(x0, _) in NORTH_OFFICES.iter().chain(&SOUTH_OFFICES) {
        if x0 > 0.0 && (x0 - 23.2).abs() > 1e-9 {
            m.fill_rect(x0 - WALL / 2.0, MAIN[1], x0 + WALL / 2.0, north_back);
            m.fill_rect(x0 - WALL / 2.0, south_back, x0 + WALL / 2.0, MAIN[0]);
        }
    }
    // Library | seminar room; gym | store.
    m.fill_rect(10.4, north_back, 10.5, BUILDING_H);
    m.fill_rect(33.5, 0.0, 33.6, south_back);
}

fn furniture(m: &mut OccupancyMap) {
    // A table and a cabinet in each office, away from its door's way in.
    for &(x0, _) in &NORTH_OFFICES {
        m.fill_rect(x0 + 4.6, 21.0, x0 + 6.2, 22.0);
        m.fill_rect(x0 + 0.3, 22.8, x0 + 1.5, 23.4);
    }
    for &(x0, _) in &SOUTH_OFFICES {
        m.fill_rect(x0 + 4.6, 8.5, x0 + 6.2, 9.5);
        m.fill_rect(x0 + 0.3, 7.1, x0 + 1.5, 7.7);
    }
    // Library shelves; the seminar table.
    for y in [26.0, 28.5, 31.0] {
        m.fill_rect(1.0, y, 8.5, y + 0.4);
    }
    m.fill_rect(12.5, 29.5, 18.0, 30.8);
    // Cafeteria tables.
    for x in [27.0, 31.0, 35.0, 39.0] {
        m.fill_rect(x, 28.5, x + 1.2, 29.7);
    }
    m.fill_rect(41.0, 24.0, 43.9, 24.8); // the counter
                                         // Workshop benches; gym mats; store shelves.
    m.fill_rect(2.0, 0.1, 18.0, 0.9);
    m.fill_rect(26.5, 5.0, 31.5, 6.0);
    m.fill_rect(36.0, 1.0, 43.0, 1.5);
    m.fill_rect(36.0, 4.0, 43.0, 4.5);
    // A column in the main corridor, a bench along it, a bench in the cross corridor.
    m.fill_rect(12.5, MAIN[0], 12.8, MAIN[0] + 0.3);
    m.fill_rect(30.0, MAIN[1] - 0.4, 31.5, MAIN[1]);
    m.fill_rect(CROSS[1] - 0.4, 9.0, CROSS[1], 10.5);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Footprint;

    #[test]
    fn every_door_is_open_and_between_90_and_120_cm_and_the_corridors_are_free() {
        let m = building();
        for d in building_doors() {
            let [x, y] = d.centre();
            assert!(!m.is_occupied(x, y), "{} at ({x}, {y}) is open", d.name);
            assert!((0.9..=1.2).contains(&d.width), "{}", d.name);
            // Half the width free around its centre, the wall beside it.
            assert!(m.distance_at(x, y) >= d.width / 2.0 - 0.05, "{}", d.name);
        }
        let fp = Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.0125,
        );
        for x in [2.0, 12.0, 22.0, 32.0, 42.0] {
            assert!(
                !m.footprint_collides(&fp, x, 15.2, 0.0),
                "main corridor at x = {x}"
            );
        }
        for y in [2.0, 8.0, 15.2, 24.0, 30.0] {
            assert!(
                !m.footprint_collides(&fp, 22.0, y, 1.57),
                "cross corridor at y = {y}"
            );
        }
        // Negative control: a wall is seen as one.
        assert!(m.is_occupied(CROSS[0] - 0.05, 10.0));
    }
}
