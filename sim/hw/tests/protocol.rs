//! Contract: the adapter's parsers take any bytes without panicking (the RoboForth reply
//! framer and `WHERE` reader, the radar and IMU frame readers, the configuration file),
//! what either side writes, the other reads back exactly, and the client tells an error
//! reply, garbage, silence and a late reply to an earlier command apart.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use sim_hw::roboforth::{self, Where, parse_reply, parse_where};
use sim_hw::wire;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 512,
        // A fixed seed: the same cases on every run and machine.
        rng_seed: proptest::test_runner::RngSeed::Fixed(12),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Bytes a controller might send: mostly reply-like text with prompts, CRs, LFs and `OK`s,
/// sometimes anything at all.
fn replyish() -> impl Strategy<Value = Vec<u8>> {
    let token = prop_oneof![
        Just(b"OK".to_vec()),
        Just(b"\r\n".to_vec()),
        Just(b">".to_vec()),
        Just(b"ENC".to_vec()),
        Just(b" ".to_vec()),
        "[-0-9 ]{0,12}".prop_map(|s| s.into_bytes()),
        "[A-Z?:]{0,8}".prop_map(|s| s.into_bytes()),
        proptest::collection::vec(any::<u8>(), 0..4),
    ];
    proptest::collection::vec(token, 0..40).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn no_byte_string_panics_the_reply_parser(bytes in replyish(), cmd in "[A-Z ]{0,10}") {
        match parse_reply(&bytes, &cmd) {
            Ok(Some((reply, used))) => {
                prop_assert!(used >= 1 && used <= bytes.len());
                prop_assert_eq!(bytes[used - 1], roboforth::PROMPT);
                let _ = parse_where(&reply);
            }
            // Incomplete: no prompt at the start of a line yet.
            Ok(None) => {
                let at_line_start = |i: usize| i == 0 || matches!(bytes[i - 1], b'\r' | b'\n');
                let prompt = (0..bytes.len()).any(|i| bytes[i] == roboforth::PROMPT && at_line_start(i));
                prop_assert!(!prompt);
            }
            Err(_) => {}
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic_any_reader(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = parse_reply(&bytes, "WHERE");
        let _ = wire::read_sweep(&mut bytes.as_slice());
        let _ = wire::read_imu(&mut bytes.as_slice());
        let _ = wire::read_line(&mut bytes.as_slice());
        let text = String::from_utf8_lossy(&bytes);
        let _ = sim_hw::R17Config::parse(&text, "fuzz.toml");
    }

    #[test]
    fn a_where_reply_round_trips(m in proptest::array::uniform6(-10_000_000i64..10_000_000),
                                 e in proptest::array::uniform6(-10_000_000i64..10_000_000)) {
        let w = Where { motor: m, encoder: e };
        let text = roboforth::format_ok("WHERE", &roboforth::format_where(&w));
        let (r, used) = parse_reply(text.as_bytes(), "WHERE").unwrap().unwrap();
        prop_assert_eq!(used, text.len());
        prop_assert!(r.ok);
        prop_assert_eq!(parse_where(&r).unwrap(), w);
    }

    #[test]
    fn an_error_reply_is_never_ok(cmd in "[A-Z]{1,8}", msg in "[A-Z0-9 :?]{0,30}") {
        prop_assume!(!msg.trim_end().ends_with("OK"));
        let text = roboforth::format_error(&cmd, &msg);
        let (r, _) = parse_reply(text.as_bytes(), &cmd).unwrap().unwrap();
        prop_assert!(!r.ok);
    }

    #[test]
    fn sweep_frames_round_trip(seq in any::<u32>(), t in -1e6f64..1e6,
                               s in proptest::collection::vec(any::<(f32, f32)>(), 0..64)) {
        let f = wire::SweepFrame {
            seq,
            t_s: t,
            samples: s.iter().map(|(a, b)| [*a, *b]).collect(),
            end: false,
        };
        let mut buf = Vec::new();
        wire::write_sweep(&mut buf, &f).unwrap();
        let g = wire::read_sweep(&mut buf.as_slice()).unwrap();
        prop_assert_eq!(g.seq, f.seq);
        prop_assert_eq!(g.t_s.to_bits(), f.t_s.to_bits());
        let bits = |v: &[[f32; 2]]| v.iter().map(|[a, b]| (a.to_bits(), b.to_bits())).collect::<Vec<_>>();
        prop_assert_eq!(bits(&g.samples), bits(&f.samples));
    }
}

/// A controller on a loopback socket whose other end plays `script` (bytes written after
/// reading each command), for the client's exchanges.
fn scripted(script: Vec<Vec<u8>>) -> sim_hw::Controller {
    use std::io::{Read, Write};
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let at = l.local_addr().unwrap();
    std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let mut b = [0u8; 256];
        for reply in script {
            // One command, up to its CR.
            let mut got = Vec::new();
            while !got.contains(&b'\r') {
                let n = s.read(&mut b).unwrap();
                if n == 0 {
                    return;
                }
                got.extend_from_slice(&b[..n]);
            }
            s.write_all(&reply).unwrap();
        }
        // Hold the line open until the client is done.
        let _ = s.read(&mut b);
    });
    let port = sim_hw::open_port(
        &sim_hw::PortSpec::parse(&format!("tcp://{at}")).unwrap(),
        std::time::Duration::from_secs(5),
    )
    .unwrap();
    sim_hw::Controller::new(port, std::time::Duration::from_secs(5))
}

#[test]
fn a_late_reply_to_an_earlier_command_is_not_taken_for_this_one() {
    // The reply to a WHERE that timed out arrives ahead of STOP's own.
    let late = roboforth::format_ok("WHERE", &["1 2 3 4 5 6".into(), "ENC 1 2 3 4 5 6".into()]);
    let own = roboforth::format_ok("STOP", &[]);
    let mut c = scripted(vec![format!("{late}{own}").into_bytes()]);
    let r = c.exchange("STOP").unwrap();
    assert!(r.ok && r.echoed && r.lines.is_empty(), "{r:?}");
}

#[test]
fn error_garbage_and_silence_are_told_apart_and_name_the_command() {
    let mut c = scripted(vec![
        roboforth::format_error("RUN", "RUN ? NO ROUTE").into_bytes(),
        b"WHERE\r\n\x00\x01\r\n>".to_vec(),
        Vec::new(),
    ]);
    c.reply_timeout = std::time::Duration::from_millis(200);
    match c.exchange("RUN") {
        Err(sim_hw::HwError::ErrorReply { command, reply }) => {
            assert_eq!(
                (command.as_str(), reply.as_str()),
                ("RUN", "RUN ? NO ROUTE")
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        c.exchange("WHERE"),
        Err(sim_hw::HwError::Garbage { command, .. }) if command == "WHERE"
    ));
    match c.exchange("START") {
        Err(sim_hw::HwError::Timeout { command, timeout_s }) => {
            assert_eq!(command, "START");
            assert!((timeout_s - 0.2).abs() < 1e-9, "{timeout_s}");
        }
        other => panic!("{other:?}"),
    }
}
