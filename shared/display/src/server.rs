//! The display's web server, beside the process's loop: the page at `/`, the newest frame at
//! `/frame.json`, and every new frame pushed to each page over a WebSocket at `/live`. The
//! loop only swaps in the newest frame (a lock held for a pointer's copy); the threads here
//! do all the network I/O, so a slow or vanished browser never holds the loop.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;
use tiny_http::{Header, Request, Response, Server};

/// The page: its script draws whatever frames arrive.
pub const PAGE: &str = include_str!("page.html");
/// Pages served at once; more are refused (a display has one screen, a carer a second).
pub const MAX_PAGES: usize = 8;

/// The newest frame and how many came before it.
#[derive(Default)]
struct Latest {
    json: Arc<str>,
    generation: u64,
}

struct Shared {
    latest: Mutex<Latest>,
    changed: Condvar,
    stop: AtomicBool,
    pages: AtomicUsize,
}

/// Why the server did not start.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address could not be listened on (in use, not this machine's, no permission).
    #[error("cannot listen on {0}: {1}")]
    Listen(String, String),
    /// The server's thread could not be started.
    #[error("cannot start the display's thread: {0}")]
    Thread(String),
}

/// A running server; stopped when dropped.
pub struct DisplayServer {
    shared: Arc<Shared>,
    server: Arc<Server>,
    accept: Option<JoinHandle<()>>,
    /// The address it listens on (the port chosen when 0 was asked).
    pub address: String,
}

impl DisplayServer {
    /// Listens on `bind:port` (`port` 0: any free one).
    pub fn start(bind: &str, port: u16) -> Result<Self, ServeError> {
        let asked = format!("{bind}:{port}");
        let server =
            Server::http(&asked).map_err(|e| ServeError::Listen(asked.clone(), e.to_string()))?;
        let address = server
            .server_addr()
            .to_ip()
            .map_or(asked, |a| a.to_string());
        let server = Arc::new(server);
        let shared = Arc::new(Shared {
            latest: Mutex::new(Latest::default()),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
            pages: AtomicUsize::new(0),
        });
        let (s, sh) = (server.clone(), shared.clone());
        let accept = std::thread::Builder::new()
            .name("display http".into())
            .spawn(move || accept_loop(&s, &sh))
            .map_err(|e| ServeError::Thread(e.to_string()))?;
        Ok(Self {
            shared,
            server,
            accept: Some(accept),
            address,
        })
    }

    /// Makes `json` the newest frame and wakes the pages' threads.
    pub fn publish(&self, json: String) {
        if let Ok(mut l) = self.shared.latest.lock() {
            (l.json, l.generation) = (json.into(), l.generation + 1);
        }
        self.shared.changed.notify_all();
    }
}

impl Drop for DisplayServer {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.changed.notify_all();
        self.server.unblock();
        if let Some(a) = self.accept.take() {
            let _ = a.join();
        }
    }
}

fn accept_loop(server: &Server, shared: &Arc<Shared>) {
    while !shared.stop.load(Ordering::SeqCst) {
        match server.recv_timeout(Duration::from_millis(500)) {
            Ok(Some(request)) => answer(request, shared),
            Ok(None) => {}
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

fn header(name: &str, value: &str) -> Option<Header> {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).ok()
}

fn answer(request: Request, shared: &Arc<Shared>) {
    let path = request.url().split('?').next().unwrap_or("").to_string();
    let typed = |body: String, kind: &str| {
        let mut r = Response::from_string(body);
        let headers = [
            header("Content-Type", kind),
            header("Cache-Control", "no-store"),
        ];
        for h in headers.into_iter().flatten() {
            r.add_header(h);
        }
        r
    };
    let _ = match path.as_str() {
        "/" | "/index.html" => request.respond(typed(PAGE.into(), "text/html; charset=utf-8")),
        "/frame.json" => {
            let json = shared
                .latest
                .lock()
                .map(|l| l.json.to_string())
                .unwrap_or_default();
            request.respond(typed(json, "application/json"))
        }
        "/live" => return live(request, shared),
        _ => request.respond(Response::from_string("not found").with_status_code(404)),
    };
}

/// Upgrades to a WebSocket and sends every new frame until the page goes.
fn live(request: Request, shared: &Arc<Shared>) {
    let key = request
        .headers()
        .iter()
        .find(|h| h.field.equiv("Sec-WebSocket-Key"))
        .map(|h| h.value.as_str().to_string());
    let full = shared.pages.load(Ordering::SeqCst) >= MAX_PAGES;
    let Some(key) = key.filter(|_| !full) else {
        let _ = request.respond(Response::from_string("no").with_status_code(400));
        return;
    };
    let accept = tungstenite::handshake::derive_accept_key(key.as_bytes());
    let mut response = Response::empty(101);
    for (n, v) in [
        ("Upgrade", "websocket"),
        ("Connection", "Upgrade"),
        ("Sec-WebSocket-Accept", &accept),
    ] {
        if let Some(h) = header(n, v) {
            response.add_header(h);
        }
    }
    let stream = request.upgrade("websocket", response);
    let shared_for_count = shared.clone();
    let shared = shared.clone();
    shared.pages.fetch_add(1, Ordering::SeqCst);
    let spawned = std::thread::Builder::new()
        .name("display page".into())
        .spawn(move || {
            let role = tungstenite::protocol::Role::Server;
            let mut ws = tungstenite::WebSocket::from_raw_socket(stream, role, None);
            push_frames(&mut ws, &shared);
            shared_pages_done(&shared);
        });
    if spawned.is_err() {
        // No thread for the page: it falls back to polling `/frame.json`.
        shared_pages_done(&shared_for_count);
    }
}

fn shared_pages_done(shared: &Shared) {
    shared.pages.fetch_sub(1, Ordering::SeqCst);
}

fn push_frames<S: std::io::Read + std::io::Write>(
    ws: &mut tungstenite::WebSocket<S>,
    shared: &Shared,
) {
    let mut sent = 0;
    while !shared.stop.load(Ordering::SeqCst) {
        let json = {
            let Ok(l) = shared.latest.lock() else { return };
            let Ok((l, _)) =
                shared
                    .changed
                    .wait_timeout_while(l, Duration::from_millis(500), |l| l.generation == sent)
            else {
                return;
            };
            if l.generation == sent {
                continue;
            }
            sent = l.generation;
            l.json.clone()
        };
        if ws
            .send(tungstenite::Message::text(json.to_string()))
            .is_err()
        {
            return;
        }
    }
    let _ = ws.close(None);
}
