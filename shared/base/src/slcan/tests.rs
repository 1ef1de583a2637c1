use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn events(bytes: &[u8]) -> Vec<Result<Event, SlcanError>> {
    let mut r = LineReader::new();
    r.push(bytes);
    std::iter::from_fn(|| r.next_event()).collect()
}

#[test]
fn frames_and_commands_are_the_adapters_lines() {
    let mut out = Vec::new();
    let sdo = CanFrame::new(0x601, &[0x2B, 0x40, 0x60, 0x00, 0x06, 0x00, 0x00, 0x00]).unwrap();
    encode(&Command::Send(sdo), &mut out);
    assert_eq!(out, b"t60182B40600006000000\r");
    out.clear();
    encode(&Command::Bitrate(6), &mut out);
    encode(&Command::Open, &mut out);
    assert_eq!(out, b"S6\rO\r");
    let got = events(b"t60182B40600006000000\rS6\rO\r\r\x07r7010\r");
    assert_eq!(got[0], Ok(Event::Frame(sdo)));
    assert_eq!(got[1], Ok(Event::Command(Command::Bitrate(6))));
    assert_eq!(got[2], Ok(Event::Command(Command::Open)));
    assert_eq!(got[3], Ok(Event::Ok));
    assert_eq!(got[4], Ok(Event::Refused));
    let Ok(Event::Frame(rtr)) = got[5] else {
        panic!("{got:?}")
    };
    assert!(rtr.rtr && rtr.id == 0x701 && rtr.len == 0);
}

#[test]
fn a_broken_line_is_an_error_and_the_next_one_is_read() {
    let got =
        events(b"t60Z1\rt12\rt1239AA\rT123456781AA\rxyz\r0123456789012345678901234567890\rt0800\r");
    assert!(matches!(got[0], Err(SlcanError::Hex('Z'))));
    assert!(matches!(got[1], Err(SlcanError::Length { .. })));
    assert!(matches!(got[2], Err(SlcanError::Dlc(9))));
    assert!(matches!(got[3], Err(SlcanError::Extended)));
    assert!(matches!(got[4], Err(SlcanError::Unknown('x'))));
    assert!(matches!(got[5], Err(SlcanError::TooLong)));
    let Ok(Event::Frame(sync)) = got[6] else {
        panic!("{got:?}")
    };
    assert_eq!((sync.id, sync.len), (0x080, 0));
}

/// `ROLLAND_FUZZ_INPUTS` (default 10⁶) generated inputs: random bytes and random printable
/// lines into one reader, and good frame lines with one character changed or dropped, each on
/// its own. No panic; a changed line gives either an error or a frame that differs from the
/// good one only where the changed character is (slcan has no checksum: the bus's CRC is the
/// adapter's), never a frame of another length.
#[test]
fn a_million_generated_inputs_never_panic() {
    let n: usize = std::env::var("ROLLAND_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let mut rng = ChaCha8Rng::seed_from_u64(402);
    let good = CanFrame::new(0x181, &[0x37, 0x06, 0x10, 0x27, 0x00, 0x00]).unwrap();
    let mut line = Vec::new();
    encode_received(&good, &mut line);
    let mut shared = LineReader::new();
    let mut input = Vec::with_capacity(64);
    for i in 0..n {
        input.clear();
        match i % 4 {
            0 => input.extend((0..rng.gen_range(0..40)).map(|_| rng.gen::<u8>())),
            1 => {
                let alphabet = b"tTrR0123456789ABCDEFSOC\r\x07";
                let n = rng.gen_range(0..30);
                input.extend((0..n).map(|_| alphabet[rng.gen_range(0..alphabet.len())]));
            }
            2 => {
                input.extend_from_slice(&line);
                let k = rng.gen_range(0..line.len() - 1);
                input[k] = rng.gen_range(0x20..0x7F);
            }
            _ => {
                input.extend_from_slice(&line);
                input.remove(rng.gen_range(0..line.len() - 1));
            }
        }
        if i % 4 < 2 {
            shared.push(&input);
            while shared.next_event().is_some() {}
            continue;
        }
        for e in events(&input) {
            if let Ok(Event::Frame(f)) = e {
                assert_eq!(
                    f.len,
                    good.len,
                    "input {i}: {:?}",
                    String::from_utf8_lossy(&input)
                );
            }
        }
    }
}
