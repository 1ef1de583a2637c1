//! Driving by the BCI in the running set (lockstep, the built-in office): the simulated user
//! looks at the lights of the directions wanted, the simulator makes their EEG, the bci
//! process decides it, and hmi drives the routes the commands score best — along the corridor
//! and into the room meant, with 0 collisions. Negative control: EEG with no SSVEP in it
//! (an SNR of −60 dB) moves the chair nowhere.

mod common;

use rolland_run::report::Report;
use rolland_world::scenario::Scenario;
use std::path::Path;

fn run(snr_db: &str) -> Report {
    let path = common::repo().join("scenarios/office_bci.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("snr_db = -14.0", &format!("snr_db = {snr_db}"));
    common::lockstep_report(&Scenario::parse(&text, Path::new(&path)).unwrap())
}

#[test]
fn a_bci_user_drives_into_the_room_meant() {
    let r = run("-14.0");
    println!("{:?} {:.1} m {:?}", r.final_pose, r.distance_m, r.bci);
    assert_eq!(r.collisions, 0);
    let [x, y, _] = r.final_pose;
    assert!(
        (6.0..12.0).contains(&x) && y > 7.2,
        "in the northern room: {:?}",
        r.final_pose
    );
}

#[test]
fn negative_control_eeg_without_ssvep_moves_the_chair_nowhere() {
    let r = run("-60.0");
    println!("{:?} {:.1} m", r.final_pose, r.distance_m);
    assert!(r.distance_m < 0.5, "{:.1} m driven on noise", r.distance_m);
    assert_eq!(r.bci.correct, 0, "{:?}", r.bci);
    assert!(r.bci.looks >= 1, "the person did look: {:?}", r.bci);
}
