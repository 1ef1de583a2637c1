use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn messages_have_their_standard_identifiers_and_bytes() {
    let start = Message::Nmt {
        command: nmt::START,
        node: 0,
    }
    .encode();
    assert_eq!((start.id, start.data()), (0x000, &[0x01, 0x00][..]));
    assert_eq!(Message::Sync.encode().id, 0x080);
    // Controlword "shutdown" (0x6040 = 6) to node 1: 601 2B 40 60 00 06 00 00 00.
    let w = sdo_write(1, 0x6040, 0, 6, 2).encode();
    assert_eq!(
        (w.id, w.data()),
        (0x601, &[0x2B, 0x40, 0x60, 0x00, 0x06, 0, 0, 0][..])
    );
    let hb = Message::Heartbeat {
        node: 2,
        state: state::OPERATIONAL,
    }
    .encode();
    assert_eq!((hb.id, hb.data()), (0x702, &[0x05][..]));
    let tpdo = Message::Tpdo {
        node: 2,
        pdo: 1,
        len: 6,
        data: [1, 2, 3, 4, 5, 6, 0, 0],
    }
    .encode();
    assert_eq!((tpdo.id, tpdo.len), (0x182, 6));
    let rpdo = Message::Rpdo {
        node: 1,
        pdo: 1,
        len: 6,
        data: [0; 8],
    }
    .encode();
    assert_eq!(rpdo.id, 0x201);
    let e = Message::Emergency {
        node: 1,
        code: 0x8130,
        register: 0x11,
        vendor: [0; 5],
    };
    assert_eq!(e.encode().id, 0x081);
    for m in [w, hb, tpdo, rpdo, e.encode(), start] {
        let back = Message::decode(&m).unwrap().encode();
        assert_eq!(back, m);
    }
}

#[test]
fn a_frame_of_the_wrong_length_for_its_kind_is_no_message() {
    let short_sdo = CanFrame::new(0x581, &[0x60, 0x40, 0x60]).unwrap();
    assert!(matches!(
        Message::decode(&short_sdo),
        Err(CanOpenError::Length { .. })
    ));
    let long_heartbeat = CanFrame::new(0x701, &[5, 0]).unwrap();
    assert!(matches!(
        Message::decode(&long_heartbeat),
        Err(CanOpenError::Length { .. })
    ));
    let sync_with_data = CanFrame::new(0x080, &[1]).unwrap();
    assert!(Message::decode(&sync_with_data).is_err());
    let rtr = CanFrame {
        id: 0x701,
        rtr: true,
        ..CanFrame::default()
    };
    assert_eq!(Message::decode(&rtr), Err(CanOpenError::Remote(0x701)));
}

/// `ROLLAND_FUZZ_INPUTS` (default 10⁶) random frames: no panic, and every message decoded
/// encodes back to the very frame (nothing is made up or lost in between).
#[test]
fn a_million_random_frames_never_panic_and_decode_exactly() {
    let n: usize = std::env::var("ROLLAND_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let mut rng = ChaCha8Rng::seed_from_u64(301);
    for _ in 0..n {
        let len = rng.gen_range(0..=8);
        let data: Vec<u8> = (0..len).map(|_| rng.gen()).collect();
        let mut f = CanFrame::new(rng.gen_range(0..=0x7FF), &data).unwrap();
        f.rtr = rng.gen_ratio(1, 20);
        if let Ok(m) = Message::decode(&f) {
            assert_eq!(m.encode(), f, "{m:?}");
        }
    }
}
