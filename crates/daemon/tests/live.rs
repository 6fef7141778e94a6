//! The live Foxglove server against a client written from the WebSocket protocol's
//! specification (v1: `serverInfo`, `advertise`, `subscribe`, binary Message Data frames).

use std::net::TcpStream;
use std::time::{Duration, Instant};

use rhythm_daemon::TickRecord;
use rhythm_daemon::channels::{Channels, index};
use rhythm_daemon::live::Live;
use rhythm_robot::RobotModel;
use serde_json::Value;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(live: &Live) -> Client {
    let mut request = format!("ws://{}", live.local_addr())
        .into_client_request()
        .unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(request).unwrap();
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.sdk.v1"
    );
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    ws
}

/// The next text or binary frame, if one arrives within the read timeout (200 ms).
fn try_next(ws: &mut Client) -> Option<Message> {
    match ws.read() {
        Ok(m @ (Message::Text(_) | Message::Binary(_))) => Some(m),
        Ok(_) => None,
        Err(tungstenite::Error::Io(e))
            if matches!(
                e.kind(),
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
            ) =>
        {
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// The next text or binary frame, waiting at most until `deadline`.
fn next(ws: &mut Client, deadline: Instant) -> Message {
    loop {
        assert!(Instant::now() < deadline, "nothing arrived in time");
        if let Some(m) = try_next(ws) {
            return m;
        }
    }
}

fn channels() -> Channels {
    Channels::new(vec!["x".into(), "y".into()], RobotModel::hoap2())
}

/// Reads until every channel is advertised; returns the advertised channels by topic (id,
/// schema name).
fn advertised(ws: &mut Client, deadline: Instant) -> Vec<(String, u64, String)> {
    let mut seen = Vec::new();
    let mut info = false;
    while seen.len() < index::COUNT {
        if let Message::Text(t) = next(ws, deadline) {
            let v: Value = serde_json::from_str(&t).unwrap();
            match v["op"].as_str() {
                Some("serverInfo") => info = true,
                Some("advertise") => {
                    for c in v["channels"].as_array().unwrap() {
                        assert_eq!(c["encoding"], "json");
                        assert_eq!(c["schemaEncoding"], "jsonschema");
                        seen.push((
                            c["topic"].as_str().unwrap().to_owned(),
                            c["id"].as_u64().unwrap(),
                            c["schemaName"].as_str().unwrap().to_owned(),
                        ));
                    }
                }
                _ => {}
            }
        }
    }
    assert!(info, "serverInfo comes first");
    seen
}

#[test]
fn a_client_subscribes_and_receives_the_recordings_messages() {
    let channels = channels();
    let live = Live::start(([127, 0, 0, 1], 0).into(), 64, channels.list()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut ws = connect(&live);
    let ads = advertised(&mut ws, deadline);
    let (_, tf, schema) = ads.iter().find(|(t, _, _)| t == "/tf").unwrap();
    assert_eq!(schema, "foxglove.FrameTransforms");
    let joints = ads
        .iter()
        .find(|(t, _, _)| t == "/rhythm/joint_states")
        .unwrap();
    assert_eq!(joints.2, "sensor_msgs/msg/JointState");
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": [
        {"id": 7, "channelId": tf}, {"id": 8, "channelId": joints.1}]});
    ws.send(Message::text(subscribe.to_string())).unwrap();
    let mut record = TickRecord {
        n_dof: 2,
        n_clocks: 1,
        ..TickRecord::default()
    };
    record.joint_state = Some(([0.2; 8], [0.0; 8], [0.1; 8]));
    let messages = channels.tick(&record, 1_700_000_000_123_456_789);
    let (_, tf_bytes) = messages.iter().find(|(i, _)| *i == index::TF).unwrap();
    let mut got = [false; 2];
    // A subscription takes effect asynchronously: log until both have arrived.
    while got != [true, true] {
        for (i, data) in &messages {
            live.log(*i, data, 1_700_000_000_123_456_789);
        }
        assert!(
            Instant::now() < deadline,
            "the subscriptions delivered nothing"
        );
        let Some(Message::Binary(frame)) = try_next(&mut ws) else {
            continue;
        };
        assert_eq!(frame[0], 0x01, "Message Data opcode");
        let sub = u32::from_le_bytes(frame[1..5].try_into().unwrap());
        let time = u64::from_le_bytes(frame[5..13].try_into().unwrap());
        assert_eq!(time, 1_700_000_000_123_456_789);
        match sub {
            7 => {
                assert_eq!(&frame[13..], &tf_bytes[..]);
                got[0] = true;
            }
            8 => {
                let v: Value = serde_json::from_slice(&frame[13..]).unwrap();
                assert_eq!(v["name"][0], "right_shoulder_pitch");
                assert_eq!(v["effort"][7], 0.1);
                got[1] = true;
            }
            other => panic!("subscription {other} was never asked for"),
        }
    }
    assert_eq!(live.clients(), 1);
}

#[test]
fn a_client_that_never_reads_does_not_hold_up_the_sender() {
    let channels = channels();
    let live = Live::start(([127, 0, 0, 1], 0).into(), 16, channels.list()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut stalled = connect(&live);
    let ads = advertised(&mut stalled, deadline);
    let subscriptions: Vec<Value> = ads
        .iter()
        .map(|(_, id, _)| serde_json::json!({"id": id, "channelId": id}))
        .collect();
    stalled
        .send(Message::text(
            serde_json::json!({"op": "subscribe", "subscriptions": subscriptions}).to_string(),
        ))
        .unwrap();
    // A second client that does read, to see that the subscriptions are live.
    let mut reader = connect(&live);
    let ads = advertised(&mut reader, deadline);
    let learner = ads
        .iter()
        .find(|(t, _, _)| t == "/rhythm/learner")
        .unwrap()
        .1;
    reader
        .send(Message::text(
            serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": learner}]})
                .to_string(),
        ))
        .unwrap();
    let description = channels.robot_description();
    // Far more than the stalled client's socket buffers and its 16-message queue hold: a
    // sender that waited for it would never finish.
    for k in 0..20_000u64 {
        live.log(index::ROBOT_DESCRIPTION, &description, k);
        live.log(index::LEARNER, b"{}", k);
    }
    // The reader's subscription takes effect asynchronously: log until a message arrives.
    loop {
        assert!(
            Instant::now() < deadline,
            "the reading client received nothing"
        );
        live.log(index::LEARNER, b"{}", 0);
        if let Some(Message::Binary(b)) = try_next(&mut reader) {
            assert_eq!(&b[13..], b"{}");
            break;
        }
    }
    drop(stalled);
}
