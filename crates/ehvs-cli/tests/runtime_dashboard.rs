//! Issue 17 acceptance: `ehvs run --dashboard` against `ehvs rig-server`
//! on loopback. A viewer reads `GET /events` (Server-Sent Events) during
//! the run with a plain HTTP client over a TcpStream and a parser of its
//! own (ehvs-live's test support: `str::parse::<f64>`, not serde), and
//! every event received must equal its cycle's row of the run log, value
//! for value and bit for bit; `/status` says running, then the stream ends
//! with the `finish` event holding the final metrics.

#![allow(clippy::float_cmp)] // the log and the events carry the same f64 text

#[path = "../../ehvs-live/tests/support/mod.rs"]
mod live_support;
mod runtime_support;

use std::io::{BufRead as _, BufReader};
use std::net::SocketAddr;
use std::time::Duration;

use live_support::{EventStream, get, parse_event};
use runtime_support::{Bench, Guard, Server, read_log, serial};

#[test]
fn every_event_is_its_log_row() {
    let _serial = serial();
    let b = Bench::new();
    let log = &b.log;
    let server = Server::start("127.0.0.1:0", 10.0, 8);
    // 30 s at time scale 10: 301 cycles of 10 ms.
    let mut run = Guard::spawn(
        b.run(server.addr)
            .args(["--duration", "30", "--time-scale", "10"])
            .args(["--dashboard", "127.0.0.1:0"]),
    );
    let mut err = BufReader::new(run.0.as_mut().unwrap().stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let url = line
        .trim()
        .strip_prefix("dashboard: ")
        .unwrap_or_else(|| panic!("first stderr line {line:?}"));
    let addr: SocketAddr = url
        .strip_prefix("http://")
        .and_then(|s| s.strip_suffix('/'))
        .unwrap()
        .parse()
        .unwrap();
    assert!(addr.ip().is_loopback());
    let mut viewer = EventStream::open(addr);
    let status = get(addr, "/status").text();
    assert!(status.contains("\"controller\""), "{status}");

    let mut events = Vec::new();
    let finish = loop {
        let ev = viewer.next_event().expect("the stream ends with finish");
        if ev.kind == "finish" {
            break ev;
        }
        assert_eq!(ev.kind, "");
        assert_eq!(ev.data.len(), 1, "one data line per cycle: {ev:?}");
        events.push(parse_event(&ev.data[0]));
    };
    let out = run.wait_output(Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let fin: serde_json::Value = serde_json::from_str(&finish.data[0]).unwrap();
    assert_eq!(fin["state"], "finished");
    assert_eq!(fin["cycles"], 301);
    assert!(fin["metrics"].is_object(), "{fin}");

    let rows = read_log(log);
    assert_eq!(rows.len(), 301);
    // The viewer connected during the run: it gets the cycles from then
    // on, in order and without a gap (one viewer, nothing decimated).
    assert!(events.len() >= 150, "{} events", events.len());
    let num = |fields: &[(String, Option<String>)], key: &str| -> Option<f64> {
        let (_, v) = fields
            .iter()
            .find(|(k, _)| k == key)
            .unwrap_or_else(|| panic!("no {key} in {fields:?}"));
        v.as_ref().map(|s| s.parse().unwrap())
    };
    let flag = |fields: &[(String, Option<String>)], key: &str| {
        let (_, v) = fields.iter().find(|(k, _)| k == key).unwrap();
        v.as_deref() == Some("true")
    };
    let k0 = num(&events[0], "k").unwrap() as usize;
    for (i, ev) in events.iter().enumerate() {
        let k = num(ev, "k").unwrap() as usize;
        assert_eq!(k, k0 + i, "consecutive cycles");
        let r = &rows[k];
        assert_eq!(num(ev, "t_s").unwrap().to_bits(), r.t.to_bits(), "k {k}");
        assert_eq!(num(ev, "y_d").unwrap().to_bits(), r.y_d.to_bits(), "k {k}");
        assert_eq!(
            num(ev, "y").map(f64::to_bits),
            r.y.map(f64::to_bits),
            "k {k}"
        );
        assert_eq!(num(ev, "v").unwrap().to_bits(), r.v.to_bits(), "k {k}");
        assert_eq!(
            num(ev, "v_ff").unwrap().to_bits(),
            r.u_ff.to_bits(),
            "k {k}"
        );
        assert_eq!(
            num(ev, "v_fb").unwrap().to_bits(),
            r.u_fb.to_bits(),
            "k {k}"
        );
        assert_eq!(flag(ev, "fault"), r.io_error, "k {k}");
        assert_eq!(flag(ev, "slip"), r.slip, "k {k}");
    }
    assert_eq!(k0 + events.len(), 301, "every cycle to the last");
}
