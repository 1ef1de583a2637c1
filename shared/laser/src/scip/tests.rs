use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scan(start: u16, end: u16, stamp: u32) -> Scan {
    let n = steps(start, end, 1);
    Scan {
        command: *b"MD",
        status: STATUS_SCAN,
        start,
        end,
        cluster: 1,
        timestamp_ms: stamp,
        ranges_mm: (0..n as u32).map(|k| 20 + (k * 37) % 30_000).collect(),
    }
}

fn echo_of(s: &Scan) -> Vec<u8> {
    let mut e = Vec::new();
    let command = match &s.command {
        b"GD" => Command::Get {
            start: s.start,
            end: s.end,
            cluster: s.cluster,
        },
        _ => Command::Measure {
            start: s.start,
            end: s.end,
            cluster: s.cluster,
            skip: 0,
            scans: 0,
        },
    };
    command.encode(&mut e);
    e.pop();
    e
}

fn bytes_of(s: &Scan) -> Vec<u8> {
    let mut out = Vec::new();
    Reply::Scan(s.clone()).encode(&echo_of(s), &mut out);
    out
}

fn read_all(reader: &mut ReplyReader) -> Vec<Result<Reply, ScipError>> {
    std::iter::from_fn(|| reader.next_reply()).collect()
}

#[test]
fn checksums_and_numbers_are_the_specifications() {
    // The specification's examples: status "00" is sent "00P"; "CB" is 1234, "1Dh" 5432.
    assert_eq!(checksum(b"00"), b'P');
    assert_eq!(checksum(b"DMIN:20"), b'4');
    assert_eq!(checksum(b"VEND:Hokuyo Automatic Co.,Ltd."), b'[');
    assert_eq!(decode_number(b"CB", 0), Ok(1234));
    assert_eq!(decode_number(b"1Dh", 0), Ok(5432));
    let mut out = Vec::new();
    encode_number(5432, 3, &mut out);
    assert_eq!(out, b"1Dh");
    assert_eq!(
        decode_number(b"1p", 4),
        Err(ScipError::Digit {
            line: 4,
            byte: b'p'
        })
    );
}

#[test]
fn commands_are_the_lines_the_specification_gives() {
    let line = |c: Command| {
        let mut out = Vec::new();
        c.encode(&mut out);
        String::from_utf8(out).unwrap()
    };
    let md = Command::Measure {
        start: 44,
        end: 725,
        cluster: 1,
        skip: 0,
        scans: 0,
    };
    assert_eq!(line(md), "MD0044072501000\n");
    let gd = Command::Get {
        start: 0,
        end: 1080,
        cluster: 3,
    };
    assert_eq!(line(gd), "GD0000108003\n");
    for c in [
        md,
        gd,
        Command::LaserOn,
        Command::Time(1),
        Command::Scip2,
        Command::Quit,
    ] {
        let text = line(c);
        assert_eq!(parse_command(text.trim_end().as_bytes()), Ok(c), "{text}");
    }
    assert!(parse_command(b"MD00440725010").is_err(), "cut short");
    assert!(parse_command(b"XX").is_err());
    assert_eq!(line(Command::LaserOn), "BM\n");
    assert_eq!(line(Command::Time(1)), "TM1\n");
    assert_eq!(line(Command::Scip2), "SCIP2.0\n");
}

#[test]
fn a_scan_comes_back_as_it_was_sent_however_the_bytes_are_cut() {
    let s = scan(44, 725, 0x00AB_CDEF & 0xFF_FFFF);
    let bytes = bytes_of(&s);
    assert!(bytes.len() > 2 * DATA_LINE, "spans several data lines");
    for chunk in [1, 2, 7, 64, 65, 66, bytes.len()] {
        let mut reader = ReplyReader::new();
        let mut got = Vec::new();
        for piece in bytes.chunks(chunk) {
            reader.push(piece);
            got.extend(read_all(&mut reader));
        }
        assert_eq!(got, vec![Ok(Reply::Scan(s.clone()))], "chunks of {chunk}");
    }
}

#[test]
fn a_corrupt_byte_spoils_its_reply_only() {
    let s = scan(0, 100, 5);
    let good = bytes_of(&s);
    // Negative control: the same bytes unspoilt are read.
    let mut reader = ReplyReader::new();
    reader.push(&good);
    assert_eq!(read_all(&mut reader), vec![Ok(Reply::Scan(s.clone()))]);
    // A data character changed: its line's checksum fails; the next reply is read.
    let mut bad = good.clone();
    let at = bad.len() - 10;
    bad[at] = if bad[at] == b'0' { b'1' } else { b'0' };
    reader.push(&bad);
    reader.push(&good);
    let got = read_all(&mut reader);
    assert!(matches!(got[0], Err(ScipError::Checksum { .. })), "{got:?}");
    assert_eq!(got[1], Ok(Reply::Scan(s)));
}

#[test]
fn garbage_and_a_cut_off_reply_are_reported_and_passed_over() {
    let s = scan(0, 20, 9);
    let good = bytes_of(&s);
    let mut reader = ReplyReader::new();
    reader.push(b"\x00\xffnoise\n\n");
    reader.push(&good[..good.len() / 2]);
    reader.push(b"\n\n");
    reader.push(b"\n");
    reader.push(&good);
    let got = read_all(&mut reader);
    assert_eq!(got.len(), 3, "{got:?}");
    assert!(
        matches!(got[0], Err(ScipError::Short(_))),
        "noise without a status line"
    );
    assert!(got[1].is_err(), "the cut-off half");
    assert_eq!(got[2], Ok(Reply::Scan(s)));
}

#[test]
fn a_stream_without_an_end_is_dropped_once_too_long() {
    let s = scan(0, 20, 9);
    let mut reader = ReplyReader::new();
    reader.push(&[b'A'; 3 * MAX_REPLY]);
    let got = read_all(&mut reader);
    assert!(
        matches!(got[..], [Err(ScipError::TooLong { .. })]),
        "{got:?}"
    );
    reader.push(&[b'B'; 100]);
    assert!(read_all(&mut reader).is_empty(), "reported once");
    reader.push(b"\n\n");
    reader.push(&bytes_of(&s));
    assert_eq!(read_all(&mut reader), vec![Ok(Reply::Scan(s))]);
}

#[test]
fn parameters_and_status_replies_are_read() {
    let fields: Vec<(String, String)> = [("MODL", "UTM-30LX"), ("DMIN", "23"), ("ARES", "1440")]
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .to_vec();
    let pp = Reply::Info {
        command: *b"PP",
        fields,
    };
    let mut out = Vec::new();
    pp.encode(b"PP", &mut out);
    let line = [&b"DMIN:23;"[..], &[checksum(b"DMIN:23"), LF]].concat();
    assert!(
        out.windows(line.len()).any(|w| w == line),
        "the sum before the ';'"
    );
    let bm = Reply::Status {
        command: *b"BM",
        status: *b"02",
    };
    bm.encode(b"BM", &mut out);
    Reply::Time { time_ms: 123_456 }.encode(b"TM1", &mut out);
    let mut reader = ReplyReader::new();
    reader.push(&out);
    let got = read_all(&mut reader);
    assert_eq!(got[0], Ok(pp));
    assert_eq!(
        got[1],
        Ok(bm),
        "a refusal is a status, for the driver to name"
    );
    assert_eq!(got[2], Ok(Reply::Time { time_ms: 123_456 }));
}

/// How many generated inputs the fuzz test feeds (`ROLLAND_FUZZ_INPUTS` to change).
fn fuzz_inputs() -> usize {
    std::env::var("ROLLAND_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000)
}

#[test]
fn a_million_generated_inputs_never_panic_and_no_broken_scan_is_read() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let s = Scan {
        command: *b"GD",
        status: STATUS_OK,
        ..scan(0, 24, 77)
    };
    let good = bytes_of(&s);
    let same = |r: &Scan| {
        r.ranges_mm == s.ranges_mm && r.timestamp_ms == s.timestamp_ms && r.start == s.start
    };
    let mut reader = ReplyReader::new();
    let (mut broken, mut read) = (0, 0);
    for k in 0..fuzz_inputs() {
        let input = match k % 3 {
            // Random bytes, drawn mostly from SCIP's own alphabet.
            0 => (0..rng.gen_range(0..96))
                .map(|_| match rng.gen_bool(0.8) {
                    true => rng.gen_range(0x30..0x70),
                    false => rng.gen_range(0..=255u8),
                })
                .collect::<Vec<u8>>(),
            // A good reply with one byte changed.
            1 => {
                let mut m = good.clone();
                let at = rng.gen_range(0..m.len() - 2);
                m[at] = rng.gen();
                m
            }
            // A good reply cut short or with a byte dropped.
            _ => {
                let mut m = good.clone();
                m.remove(rng.gen_range(0..m.len() - 2));
                m
            }
        };
        if input != good {
            if let Ok(Reply::Scan(r)) = parse_reply(input.strip_suffix(b"\n\n").unwrap_or(&input)) {
                assert!(
                    same(&r),
                    "a changed reply read as a different scan: {input:?}"
                );
            }
        }
        reader.push(&input);
        while let Some(r) = reader.next_reply() {
            match r {
                Ok(Reply::Scan(r)) => {
                    assert!(same(&r), "the stream gave a scan never sent");
                    read += 1;
                }
                Ok(_) => {}
                Err(_) => broken += 1,
            }
        }
    }
    assert!(
        broken > 0 && read > 0,
        "both kinds seen: {broken} broken, {read} read"
    );
}
