//! The chair's display in a real headless browser (issue 15 item 8): Chromium from the
//! distribution's packages (`.ci/run` installs it) opens the page a live set's `display`
//! process serves, driven over its DevTools protocol. The page loads, shows the route names
//! the set offers on `hmi/routes`, a screenshot is written, and the page keeps updating;
//! negative control: with the display process frozen the page says it is not updating and
//! its frames stop; thawed it updates again, and it follows the display the supervisor
//! restarts after it is killed.

mod common;

use rolland_messages::*;
use rolland_runtime::ipc::RunIdentity;
use rolland_runtime::Ipc;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Chromium, if this machine has it.
fn chromium() -> Option<&'static str> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// A headless Chromium on `url`, and its DevTools page socket.
struct Browser {
    child: Child,
    page: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next_id: u64,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn open(exe: &str, url: &str) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        // The flags of a closed network (the machine notes, `env`): no background connections.
        let child = Command::new(exe)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--remote-debugging-port=0",
                "--window-size=1280,800",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg(url)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let port_file = profile.path().join("DevToolsActivePort");
        let port = wait_for(Duration::from_secs(30), || {
            let text = std::fs::read_to_string(&port_file).ok()?;
            text.lines().next()?.trim().parse::<u16>().ok()
        })
        .expect("Chromium's DevTools port");
        let ws_url = wait_for(Duration::from_secs(30), || page_socket(port)).expect("a page");
        let (page, _) = tungstenite::connect(ws_url.as_str()).unwrap();
        Browser {
            child,
            page,
            next_id: 0,
            _profile: profile,
        }
    }

    /// One DevTools command's result.
    fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        self.next_id += 1;
        let id = self.next_id;
        let msg = serde_json::json!({"id": id, "method": method, "params": params});
        self.page
            .send(tungstenite::Message::text(msg.to_string()))
            .unwrap();
        loop {
            let m = self.page.read().unwrap();
            let Ok(text) = m.to_text() else { continue };
            let v: serde_json::Value = serde_json::from_str(text).unwrap_or_default();
            if v["id"] == id {
                return v["result"].clone();
            }
        }
    }

    /// A JavaScript expression's value on the page.
    fn eval(&mut self, expression: &str) -> serde_json::Value {
        let params = serde_json::json!({"expression": expression, "returnByValue": true});
        self.call("Runtime.evaluate", params)["result"]["value"].clone()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn wait_for<T>(limit: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    None
}

/// The WebSocket address of the browser's first page (`/json/list`; the DevTools server
/// keeps the connection open, so the body is read by its length).
fn page_socket(port: u16) -> Option<String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    write!(
        s,
        "GET /json/list HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n"
    )
    .ok()?;
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        let text = String::from_utf8_lossy(&got).to_string();
        if let Some((head, body)) = text.split_once("\r\n\r\n") {
            let length = head.lines().find_map(|l| {
                let (k, v) = l.split_once(':')?;
                k.eq_ignore_ascii_case("content-length")
                    .then(|| v.trim().parse::<usize>().ok())?
            })?;
            if body.len() >= length {
                let list: serde_json::Value = serde_json::from_str(&body[..length]).ok()?;
                let page = list.as_array()?.iter().find(|t| t["type"] == "page")?;
                return page["webSocketDebuggerUrl"].as_str().map(String::from);
            }
        }
        let n = s.read(&mut buf).ok()?;
        if n == 0 {
            return None;
        }
        got.extend_from_slice(&buf[..n]);
    }
}

fn frame_of(b: &mut Browser) -> u64 {
    let text = b.eval("document.getElementById('frame').textContent");
    let text = text.as_str().unwrap_or("");
    text.split_whitespace()
        .nth(1)
        .and_then(|n| n.trim_end_matches(',').parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_display_shows_the_offered_routes_in_a_real_browser_and_keeps_updating() {
    let Some(exe) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI installs Chromium: .ci/run"
        );
        eprintln!("skipped: no Chromium on this machine (apt install chromium)");
        return;
    };
    let _g = common::serial();
    common::warm_table_cache();
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let dep = common::sim_deployment(
        dir.path(),
        "sim.toml",
        &[
            ("port = 8080", &format!("port = {port}")),
            // The supervisor's stall kill later than the frozen display's check lasts.
            ("stall_kill_s = 2.0", "stall_kill_s = 15.0"),
        ],
    );
    let scenario = common::repo().join("scenarios/office_routes.toml");
    let id = common::run_id("display");
    let mut run = Command::new(common::bin("rolland"))
        .args([
            "run",
            "--quiet",
            "--duration",
            "60",
            "--run-id",
            &id,
            "--report",
        ])
        .arg(dir.path().join("r.json"))
        .arg(&dep)
        .arg("--scenario")
        .arg(&scenario)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let ipc = Ipc::open(&RunIdentity::named(&id), "observer").unwrap();
    let mut routes = ipc.subscriber(topics::HMI_ROUTES).unwrap();
    let mut browser = Browser::open(exe, &format!("http://127.0.0.1:{port}/"));
    // The page lists routes once the set offers some (after the head's calibration).
    let mut offered = std::collections::BTreeSet::new();
    let shown = wait_for(Duration::from_secs(40), || {
        let _ = routes.drain(|r| {
            let n = (r.count as usize).min(MAX_ROUTES);
            offered.extend(r.routes[..n].iter().map(|o| o.name.as_str().to_string()));
        });
        let names = browser.eval("[...document.querySelectorAll('#routes li')].map(l => l.firstChild.textContent.trim().toLowerCase())");
        let names: Vec<String> = serde_json::from_value(names).unwrap_or_default();
        (!names.is_empty()).then_some(names)
    });
    let shot = browser.call(
        "Page.captureScreenshot",
        serde_json::json!({"format": "png"}),
    );
    let png = base64::Engine::decode(
        &base64::engine::general_purpose::STANDARD,
        shot["data"].as_str().unwrap_or(""),
    )
    .unwrap_or_default();
    let shot_path = common::repo().join("target/display-screenshot.png");
    std::fs::write(&shot_path, &png).unwrap();
    let first = frame_of(&mut browser);
    std::thread::sleep(Duration::from_secs(2));
    let second = frame_of(&mut browser);
    let safety = browser.eval("document.getElementById('safety').textContent");
    // Negative control: the display frozen (SIGSTOP), the page says so and its frames stop;
    // thawed, it updates again; killed, the supervisor restarts it and the page reconnects to
    // the new process (its frames counted from 1 again).
    let dep_arg = dep.display().to_string();
    let fault = |action: &str| {
        Command::new(common::bin("rolland"))
            .args([
                "fault",
                action,
                "--process",
                "display",
                "--run-id",
                &id,
                "--deployment",
                &dep_arg,
            ])
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    let stale = |b: &mut Browser| b.eval("document.body.classList.contains('stale')") == true;
    let stopped = fault("stop");
    let frozen = wait_for(Duration::from_secs(6), || stale(&mut browser).then_some(()));
    let at_freeze = frame_of(&mut browser);
    std::thread::sleep(Duration::from_millis(800));
    let still = frame_of(&mut browser);
    let thawed = fault("cont");
    let back = wait_for(Duration::from_secs(6), || {
        (!stale(&mut browser)).then_some(())
    });
    let before_kill = frame_of(&mut browser);
    let killed = fault("kill");
    let reconnected = wait_for(Duration::from_secs(20), || {
        let f = frame_of(&mut browser);
        (f > 0 && f < before_kill && !stale(&mut browser)).then_some(f)
    });
    let _ = Command::new("kill")
        .args(["-INT", &run.id().to_string()])
        .status();
    let _ = run.wait();
    let shown = shown.expect("the page lists the offered routes");
    for name in &shown {
        assert!(offered.contains(name), "{name} is not offered: {offered:?}");
    }
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 10_000,
        "screenshot {}",
        png.len()
    );
    assert!(second > first && first > 0, "frames {first} → {second}");
    assert!(
        safety.as_str().is_some_and(|s| s.starts_with("SAFETY: ")),
        "{safety}"
    );
    assert!(stopped && thawed && killed, "rolland fault");
    assert!(
        frozen.is_some(),
        "the page says it is not updating while the display is frozen"
    );
    assert_eq!(at_freeze, still, "no frames while the display is frozen");
    assert!(
        back.is_some(),
        "the page updates again once the display runs"
    );
    assert!(
        reconnected.is_some(),
        "the page follows the restarted display"
    );
    eprintln!(
        "display: routes shown {shown:?}, frames {first} → {second}, screenshot {}",
        shot_path.display()
    );
}
