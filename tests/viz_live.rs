//! The live view (issue 9, feature `live`): a WebSocket client on loopback
//! subscribes to `/viz/particles` and `/dem/stats` of a recording run, using
//! the `foxglove.sdk.v1` subprotocol, and decodes what it receives.
//! Run with `cargo test --release --features live --test viz_live`.
#![cfg(feature = "live")]

use foxglove::messages::SceneUpdate;
use prost::Message as _;
use slope::config::load;
use slope::record::{pb, McapOptions, McapSink};
use slope::runs::record::{record, RecordPlan};
use slope::sim::{World, WorldOptions};
use slope::viz::{LiveView, VizOptions, VizSink};
use std::collections::HashMap;
use std::net::TcpStream;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

/// What the client received: decoded messages with their log times.
struct Received {
    particles: Option<(u64, SceneUpdate)>,
    stats: Option<(u64, pb::FrameStats)>,
    schemas: HashMap<String, String>,
}

/// Connects, subscribes to the two topics, and reads until both were
/// decoded or 60 s passed.
fn client(port: u16) -> Received {
    let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, _) = tungstenite::client(req, stream).unwrap();
    let mut got = Received {
        particles: None,
        stats: None,
        schemas: HashMap::new(),
    };
    let mut subscription_topic: HashMap<u32, String> = HashMap::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60)
        && (got.particles.is_none() || got.stats.is_none())
    {
        let msg = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {
                continue
            }
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::TimedOut => continue,
            Err(e) => panic!("websocket: {e}"),
        };
        match msg {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                if v["op"] != "advertise" {
                    continue;
                }
                let mut subs = Vec::new();
                for ch in v["channels"].as_array().unwrap() {
                    let topic = ch["topic"].as_str().unwrap().to_string();
                    got.schemas
                        .insert(topic.clone(), ch["schemaName"].as_str().unwrap().into());
                    if topic == "/viz/particles" || topic == "/dem/stats" {
                        let id = subs.len() as u32 + 1 + subscription_topic.len() as u32;
                        subscription_topic.insert(id, topic);
                        subs.push(serde_json::json!({"id": id, "channelId": ch["id"]}));
                    }
                }
                if !subs.is_empty() {
                    let m = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                    ws.send(Message::text(m.to_string())).unwrap();
                }
            }
            Message::Binary(b) if b.first() == Some(&1) && b.len() >= 13 => {
                let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                let log_time = u64::from_le_bytes(b[5..13].try_into().unwrap());
                let data = &b[13..];
                match subscription_topic.get(&sub).map(String::as_str) {
                    Some("/viz/particles") => {
                        got.particles = Some((log_time, SceneUpdate::decode(data).unwrap()))
                    }
                    Some("/dem/stats") => {
                        got.stats = Some((log_time, pb::FrameStats::decode(data).unwrap()))
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let _ = ws.close(None);
    got
}

#[test]
fn a_loopback_client_subscribes_and_decodes_the_live_topics() {
    let view = LiveView::start("127.0.0.1:0").unwrap();
    let port = view.port();
    assert!(port > 0);
    assert!(!view.has_viewer(), "nobody subscribed yet");
    let reader = std::thread::spawn(move || client(port));
    // Wait for the subscriptions before simulating (bounded).
    let start = Instant::now();
    while !(view.has_viewer() && view.has_stats_viewer()) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the client did not subscribe"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let scene =
        load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/scenes/plate-on-pile.toml"))
            .unwrap();
    let mut w = World::new(scene, WorldOptions::default()).unwrap();
    let n = w.p.len();
    let dir = tempfile::tempdir().unwrap();
    let mut file = McapSink::create(dir.path().join("live.mcap"), McapOptions::default()).unwrap();
    let mut sink = VizSink::new(&mut file, 0, Some(view), VizOptions::default());
    let plan = RecordPlan {
        end_time: 0.004,
        frame_interval: 1e-3,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    record(&mut w, &mut sink, &plan, &AtomicBool::new(false)).unwrap();
    assert_eq!(
        sink.viz_frames(),
        0,
        "--viz-every absent: nothing into the file"
    );
    let got = reader.join().unwrap();
    assert_eq!(got.schemas["/viz/particles"], "foxglove.SceneUpdate");
    assert_eq!(got.schemas["/dem/stats"], "slope.v1.FrameStats");
    assert_eq!(got.schemas["/tf"], "foxglove.FrameTransforms");
    let (t, u) = got.particles.expect("a /viz/particles message");
    let e = &u.entities[0];
    assert_eq!(e.frame_id, "world");
    assert_eq!(e.spheres.len(), n);
    assert_eq!(
        e.timestamp.unwrap().total_nanos(),
        t,
        "entity time = log time"
    );
    let (ts, stats) = got.stats.expect("a /dem/stats message");
    assert_eq!(slope::record::time_to_ns(stats.time), Some(ts));
    assert!(stats.kinetic_energy.is_finite());
}
