use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bytes(f: &Frame) -> Vec<u8> {
    let mut v = Vec::new();
    f.encode(&mut v);
    v
}

#[test]
fn messages_carry_the_documented_checksum() {
    // The MT low-level protocol's own examples: GoToConfig and GoToMeasurement.
    assert_eq!(
        bytes(&Frame::new(mid::GO_TO_CONFIG, &[])),
        [0xFA, 0xFF, 0x30, 0x00, 0xD1]
    );
    assert_eq!(
        bytes(&Frame::new(mid::GO_TO_MEASUREMENT, &[])),
        [0xFA, 0xFF, 0x10, 0x00, 0xF1]
    );
    // SetPeriod 100 Hz: 1152 = 0x0480.
    let period = bytes(&Frame::new(mid::SET_PERIOD, &1152u16.to_be_bytes()));
    assert_eq!(period, [0xFA, 0xFF, 0x04, 0x02, 0x04, 0x80, 0x77]);
}

#[test]
fn euler_angles_round_trip_through_mtdata() {
    let e = Euler {
        roll_deg: -3.5,
        pitch_deg: 12.25,
        yaw_deg: 170.0,
        counter: 65_535,
    };
    let f = Frame::new(mid::MT_DATA, &e.encode());
    let mut r = FrameReader::new();
    r.push(&bytes(&f));
    let got = r.next_frame().unwrap().unwrap();
    assert_eq!(got.mid, mid::MT_DATA);
    assert_eq!(Euler::decode(got.data()).unwrap(), e);
    assert!(r.next_frame().is_none());
    let nan = Euler {
        pitch_deg: f32::NAN,
        ..e
    };
    assert_eq!(Euler::decode(&nan.encode()), Err(XbusError::NotFinite));
    assert_eq!(Euler::decode(&[0; 13]), Err(XbusError::DataLength(13)));
}

#[test]
fn garbage_a_bad_checksum_and_a_cut_off_message_spoil_only_themselves() {
    let e = Euler {
        roll_deg: 1.0,
        pitch_deg: 2.0,
        yaw_deg: 3.0,
        counter: 7,
    };
    let good = bytes(&Frame::new(mid::MT_DATA, &e.encode()));
    let mut bad = good.clone();
    bad[6] ^= 0x10;
    let mut stream = b"noise".to_vec();
    stream.extend_from_slice(&bad);
    stream.extend_from_slice(&good[..9]); // cut off
    stream.extend_from_slice(&good);
    let mut r = FrameReader::new();
    r.push(&stream);
    let mut frames = Vec::new();
    while let Some(f) = r.next_frame() {
        frames.push(f);
    }
    let goods: Vec<_> = frames.iter().filter_map(|f| f.ok()).collect();
    assert_eq!(goods.len(), 1, "{frames:?}");
    assert_eq!(Euler::decode(goods[0].data()).unwrap(), e);
    assert!(frames
        .iter()
        .any(|f| matches!(f, Err(XbusError::Checksum { .. }))));
}

/// `ROLLAND_FUZZ_INPUTS` (default 10⁶) generated inputs: random bytes (into one reader, so its
/// every state is met), and good messages with one byte changed or dropped (each into a fresh
/// reader: a malformed message on its own). No panic; a malformed message never gives a sample.
/// (A message cut short and completed by the bytes after it passes the 8-bit checksum once in
/// 256; the session's plausibility checks are the next line.)
#[test]
fn a_million_generated_inputs_never_panic_and_never_make_up_a_sample() {
    let n: usize = std::env::var("ROLLAND_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let e = Euler {
        roll_deg: 1.5,
        pitch_deg: -20.0,
        yaw_deg: 90.0,
        counter: 300,
    };
    let good = bytes(&Frame::new(mid::MT_DATA, &e.encode()));
    let mut r = FrameReader::new();
    let mut input = Vec::with_capacity(64);
    for i in 0..n {
        input.clear();
        match i % 3 {
            0 => input.extend((0..rng.gen_range(0..40)).map(|_| rng.gen::<u8>())),
            1 => {
                input.extend_from_slice(&good);
                let k = rng.gen_range(1..input.len());
                input[k] = input[k].wrapping_add(rng.gen_range(1..=255));
            }
            _ => {
                input.extend_from_slice(&good);
                input.remove(rng.gen_range(0..good.len()));
            }
        }
        if i % 3 != 0 {
            r = FrameReader::new();
        }
        r.push(&input);
        while let Some(f) = r.next_frame() {
            if let Ok(f) = f {
                if f.mid == mid::MT_DATA {
                    if let Ok(got) = Euler::decode(f.data()) {
                        // A single changed byte always breaks the checksum and a dropped one
                        // leaves the message incomplete: only random bytes (case 0) may
                        // happen to be a well-formed message.
                        assert!(i % 3 == 0, "input {i}: {got:?} from {input:?}");
                    }
                }
            }
        }
    }
}
