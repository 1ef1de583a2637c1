//! `rolland view --run-id ID`: a running set served over the Foxglove WebSocket protocol. A
//! client speaking the protocol as the Foxglove app does (subprotocol `foxglove.sdk.v1`) sees
//! the channels advertised, subscribes, and decodes what arrives: scans on the chair, the
//! transform tree, the evidence grid, the Voronoi and route graphs as scene primitives, the
//! safety verdict, and the exact JSON of a topic. Negative control: a run that does not
//! exist is refused with its name.

mod common;

use foxglove::messages::{FrameTransforms, Grid, LaserScan, SceneUpdate};
use foxglove::Decode;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

const SCENARIO: &str = "name = \"view\"\nduration_s = 40.0\n[world]\nbuiltin = \"office\"\n\
[start]\npose = [1.5, 6.0, 0.0]\n[[user]]\nt = 3.0\nv = 0.3\nomega = 0.0\n";

/// What arrived on a channel: its schema and the payloads.
#[derive(Default)]
struct Channel {
    topic: String,
    schema: String,
    messages: Vec<Vec<u8>>,
}

#[test]
fn the_live_view_advertises_the_set_and_its_messages_decode() {
    let dir = tempfile::tempdir().unwrap();
    let scen = common::write(dir.path(), "view.toml", SCENARIO);
    let dep = common::sim_deployment(dir.path(), "sim.toml", &[]);
    let _serial = common::serial();
    common::warm_table_cache();
    let id = common::run_id("view");
    let mut run = Command::new(common::bin("rolland"))
        .args(["run", "--quiet", "--run-id", &id, "--report"])
        .arg(dir.path().join("r.json"))
        .arg(&dep)
        .arg("--scenario")
        .arg(&scen)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let root = rolland_runtime::ipc::RunIdentity::named(&id).root;
    let t0 = Instant::now();
    while !root.join("run.toml").exists() && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut view = Command::new(common::bin("rolland"))
        .args(["view", "--run-id", &id, "--port", "0", "--duration", "25"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(view.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line
        .split("ws://127.0.0.1:")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|p| p.parse::<u16>().ok())
        .unwrap_or_else(|| panic!("no port in {line:?}"));
    let channels = watch(port, Duration::from_secs(12));
    // Both end as a person ends them (Ctrl-C), the view first: nothing of the run is left.
    let term = |c: &std::process::Child| unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    term(&view);
    assert!(view.wait().unwrap().success());
    term(&run);
    let _ = run.wait();
    common::assert_nothing_left(&id);
    check(&channels);

    // Negative control: a run that is not there.
    let out = Command::new(common::bin("rolland"))
        .args(["view", "--run-id", "no-such-run", "--port", "0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("no-such-run"),
        "{err}"
    );
}

/// Connects as the Foxglove app does, subscribes to every channel, collects for `span`.
fn watch(port: u16, span: Duration) -> BTreeMap<u32, Channel> {
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, resp) = tungstenite::connect(req).expect("connect to rolland view");
    assert_eq!(
        resp.headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok()),
        Some("foxglove.sdk.v1")
    );
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    let mut channels: BTreeMap<u32, Channel> = BTreeMap::new();
    let end = Instant::now() + span;
    while Instant::now() < end {
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["op"] == "advertise" {
                    let mut subs = Vec::new();
                    for c in v["channels"].as_array().unwrap() {
                        let cid = c["id"].as_u64().unwrap() as u32;
                        channels.insert(
                            cid,
                            Channel {
                                topic: c["topic"].as_str().unwrap().into(),
                                schema: c["schemaName"].as_str().unwrap_or("").into(),
                                messages: Vec::new(),
                            },
                        );
                        // Subscription id = channel id, to find the channel again.
                        subs.push(serde_json::json!({ "id": cid, "channelId": cid }));
                    }
                    let sub = serde_json::json!({ "op": "subscribe", "subscriptions": subs });
                    ws.send(Message::text(sub.to_string())).unwrap();
                }
            }
            Ok(Message::Binary(b)) => {
                // Opcode 1 (message data), subscription id, log time, payload.
                if b.len() > 13 && b[0] == 1 {
                    let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                    if let Some(c) = channels.get_mut(&sub) {
                        c.messages.push(b[13..].to_vec());
                    }
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("view connection: {e}"),
        }
    }
    channels
}

fn check(channels: &BTreeMap<u32, Channel>) {
    let on = |topic: &str| {
        channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| {
                let all: Vec<&str> = channels.values().map(|c| c.topic.as_str()).collect();
                panic!("{topic} not advertised: {all:?}")
            })
    };
    let last = |topic: &str| {
        let c = on(topic);
        c.messages
            .last()
            .unwrap_or_else(|| panic!("{topic}: no message arrived"))
            .clone()
    };
    for (topic, schema) in [
        ("/view/laser/front", "foxglove.LaserScan"),
        ("/tf", "foxglove.FrameTransforms"),
        ("/view/grid/evidence", "foxglove.Grid"),
        ("/view/floor_plan", "foxglove.Grid"),
        ("/view/graph/voronoi", "foxglove.SceneUpdate"),
        ("/view/route_graph", "foxglove.SceneUpdate"),
        ("/view/safety", "foxglove.SceneUpdate"),
        ("odom", "rolland.v2.Odometry"),
    ] {
        assert_eq!(on(topic).schema, schema, "{topic}");
    }
    let scan = LaserScan::decode(last("/view/laser/front").as_slice()).unwrap();
    assert!(scan.ranges.len() > 400 && scan.frame_id == "base_link");
    let tf: Vec<(String, String)> = on("/tf")
        .messages
        .iter()
        .flat_map(|m| FrameTransforms::decode(m.as_slice()).unwrap().transforms)
        .map(|t| (t.parent_frame_id, t.child_frame_id))
        .collect();
    for pair in [("odom", "base_link"), ("map", "odom")] {
        assert!(
            tf.iter().any(|(p, c)| (p.as_str(), c.as_str()) == pair),
            "{pair:?} in /tf"
        );
    }
    let grid = Grid::decode(last("/view/grid/evidence").as_slice()).unwrap();
    assert_eq!(
        grid.data.len(),
        (grid.column_count * grid.row_stride) as usize
    );
    // The office corridor: the local Voronoi graph has nodes; the route graph names places.
    let voronoi = SceneUpdate::decode(last("/view/graph/voronoi").as_slice()).unwrap();
    assert!(!voronoi.entities[0].spheres.is_empty(), "Voronoi nodes");
    let graph = SceneUpdate::decode(last("/view/route_graph").as_slice()).unwrap();
    let names: Vec<&str> = graph.entities[0]
        .texts
        .iter()
        .map(|t| t.text.as_str())
        .collect();
    assert!(names.contains(&"kitchen"), "{names:?}");
    let safety = SceneUpdate::decode(last("/view/safety").as_slice()).unwrap();
    let verdict = &safety.entities[0].texts[0].text;
    assert!(
        ["clear", "assist", "brake", "input fault"]
            .iter()
            .any(|v| verdict.starts_with(v)),
        "{verdict}"
    );
    let odom = rolland_run::recording::decode_odometry(&last("odom")).unwrap();
    assert!(odom.pose.x.is_finite() && odom.header.seq > 0);
}
