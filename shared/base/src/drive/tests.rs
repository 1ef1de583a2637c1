use super::*;
use crate::canopen::sdo_write;
use crate::cia402::controlword;

const PC: u8 = 0x7F;

/// The driver's set-up, as SDO writes, then NMT start and enable: the drive answers each write.
fn set_up(d: &mut Cia402Drive, now: u64, out: &mut Vec<Message>) {
    let writes = [
        sdo_write(
            d.node,
            object::MODES_OF_OPERATION,
            0,
            PROFILE_VELOCITY_MODE as u8 as u32,
            1,
        ),
        sdo_write(d.node, object::PRODUCER_HEARTBEAT, 0, 50, 2),
        sdo_write(
            d.node,
            object::CONSUMER_HEARTBEAT,
            1,
            (u32::from(PC) << 16) | 100,
            4,
        ),
    ];
    for w in writes {
        d.receive(now, &w, out);
    }
    assert!(
        out.iter().all(|m| matches!(
            m,
            Message::SdoResponse {
                command: sdo::DOWNLOAD_OK,
                ..
            }
        )),
        "{out:?}"
    );
    d.receive(
        now,
        &Message::Nmt {
            command: nmt::START,
            node: 0,
        },
        out,
    );
}

fn rpdo(node: u8, cw: u16, target: i32) -> Message {
    let (c, t) = (cw.to_le_bytes(), target.to_le_bytes());
    Message::Rpdo {
        node,
        pdo: 1,
        len: 6,
        data: [c[0], c[1], t[0], t[1], t[2], t[3], 0, 0],
    }
}

/// `seconds` of a 100 Hz cycle: RPDO (stepping the state machine towards operation), SYNC,
/// the PC's heartbeat while `beating`.
fn drive_for(d: &mut Cia402Drive, t0: u64, seconds: f64, target: i32, beating: bool) -> u64 {
    let mut out = Vec::new();
    let mut now = t0;
    for _ in 0..(seconds * 100.0) as usize {
        now += 10_000_000;
        let cw = d.state.towards_operation(false);
        d.receive(now, &rpdo(d.node, cw, target), &mut out);
        d.receive(now, &Message::Sync, &mut out);
        if beating {
            d.receive(
                now,
                &Message::Heartbeat {
                    node: PC,
                    state: state::OPERATIONAL,
                },
                &mut out,
            );
        }
        d.step(now, &mut out);
    }
    now
}

#[test]
fn an_enabled_drive_follows_its_target_velocity_and_reports_on_sync() {
    let mut d = Cia402Drive::new(1);
    let mut out = Vec::new();
    set_up(&mut d, 0, &mut out);
    let t = drive_for(&mut d, 0, 2.0, 5_000, true);
    assert_eq!(d.state, DriveState::OperationEnabled);
    assert!((d.velocity - 5_000.0).abs() < 1.0, "{}", d.velocity);
    assert!(d.position > 5_000.0);
    out.clear();
    d.receive(t, &Message::Sync, &mut out);
    let Message::Tpdo { pdo: 1, data, .. } = out[0] else {
        panic!("{out:?}")
    };
    assert_eq!(
        DriveState::of(u16::from_le_bytes([data[0], data[1]])),
        DriveState::OperationEnabled
    );
    assert_eq!(
        i32::from_le_bytes([data[2], data[3], data[4], data[5]]),
        5_000
    );
}

#[test]
fn a_drive_that_loses_the_pcs_heartbeat_faults_and_stops_by_itself() {
    let mut d = Cia402Drive::new(2);
    let mut out = Vec::new();
    set_up(&mut d, 0, &mut out);
    let t = drive_for(&mut d, 0, 2.0, 8_000, true);
    assert!(d.velocity > 7_900.0);
    // The PC falls silent: still commanding 8000 counts/s, but no heartbeat.
    let mut out = Vec::new();
    let mut now = t;
    for _ in 0..100 {
        now += 10_000_000;
        d.receive(
            now,
            &rpdo(2, controlword::ENABLE_OPERATION, 8_000),
            &mut out,
        );
        d.step(now, &mut out);
    }
    assert_eq!(d.state, DriveState::Fault);
    assert_eq!(d.velocity, 0.0, "at rest on its own");
    assert!(out.iter().any(|m| matches!(
        m,
        Message::Emergency {
            code: EMCY_HEARTBEAT,
            ..
        }
    )));
}

#[test]
fn negative_control_with_the_heartbeat_it_keeps_driving() {
    let mut d = Cia402Drive::new(2);
    let mut out = Vec::new();
    set_up(&mut d, 0, &mut out);
    drive_for(&mut d, 0, 3.0, 8_000, true);
    assert_eq!(d.state, DriveState::OperationEnabled);
    assert!(d.velocity > 7_900.0);
}

#[test]
fn an_unknown_object_is_refused() {
    let mut d = Cia402Drive::new(1);
    let mut out = Vec::new();
    d.receive(0, &sdo_write(1, 0x2000, 0, 1, 4), &mut out);
    assert!(matches!(
        out[0],
        Message::SdoResponse {
            command: sdo::ABORT,
            ..
        }
    ));
}
