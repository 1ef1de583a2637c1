//! `rolland goto PLACE --run-id ID`, `rolland describe "TEXT" --run-id ID` and `rolland
//! annotate NAME --run-id ID`: ask the running set's hmi to drive to a named place or where a
//! route description leads, and wait for its answer on `nav/route` (under way, or why not);
//! or to name the chair's place, answered on `hmi/status`.

use rolland_messages::*;
use rolland_runtime::monotonic_ns;
use std::time::Duration;

/// What is asked of the hmi.
enum Ask<'a> {
    Place(&'a str),
    Description(&'a str),
    Cancel,
}

/// Sends the journey (or, with `cancel`, ends it); the state the hmi answered with.
pub fn goto(place: Option<&str>, run_id: &str) -> Result<(), String> {
    if let Some(p) = place.filter(|p| p.len() > NAME_LEN || p.trim().is_empty()) {
        return Err(format!("`{p}`: a place name is 1 to {NAME_LEN} bytes"));
    }
    ask(place.map_or(Ask::Cancel, Ask::Place), run_id)
}

/// Sends a route description; the target the hmi found, or the phrase that failed.
pub fn describe(text: &str, run_id: &str) -> Result<(), String> {
    if text.len() > TEXT_LEN || text.trim().is_empty() {
        return Err(format!("a description is 1 to {TEXT_LEN} bytes"));
    }
    ask(Ask::Description(text), run_id)
}

/// Names the place where the chair stands; where it was put, or why not.
pub fn annotate(name: &str, run_id: &str) -> Result<(), String> {
    if name.len() > NAME_LEN || name.trim().is_empty() {
        return Err(format!("`{name}`: a place name is 1 to {NAME_LEN} bytes"));
    }
    let ipc = crate::attach::attach(run_id, "annotate")?;
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut status = ipc.subscriber(topics::HMI_STATUS).map_err(e)?;
    let mut request = ipc.publisher(topics::HMI_REQUEST).map_err(e)?;
    status.drain(|_| {}).map_err(e)?;
    let before = status.get().map_or(0, |s| s.namings);
    let now = monotonic_ns();
    while monotonic_ns() < now + 3_000_000_000 {
        request
            .publish_with(now, now, |r| {
                (r.request, r.place) = (HMI_REQUEST_NAME_HERE, Name::new(name))
            })
            .map_err(e)?;
        std::thread::sleep(Duration::from_millis(50));
        status.drain(|_| {}).map_err(e)?;
        let Some(s) = status.get().filter(|s| s.namings != before) else {
            continue;
        };
        let note = s.naming_note.as_str();
        if s.naming != NAMING_NAMED {
            return Err(format!("`{name}` not named: {note}"));
        }
        println!("`{name}`: {note}");
        return Ok(());
    }
    Err("no answer on hmi/status: is the hmi running?".into())
}

fn ask(what: Ask, run_id: &str) -> Result<(), String> {
    let ipc = crate::attach::attach(run_id, "goto")?;
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut route = ipc.subscriber(topics::NAV_ROUTE).map_err(e)?;
    let mut request = ipc.publisher(topics::HMI_REQUEST).map_err(e)?;
    route.drain(|_| {}).map_err(e)?;
    let before = route.get().map_or(0, |r| r.journey);
    let now = monotonic_ns();
    // A description waits for the chair to be localised and the search (milliseconds).
    let deadline = now + 3_000_000_000;
    while monotonic_ns() < deadline {
        // Published until heard: a subscriber may connect after the first sample.
        request
            .publish_with(now, now, |r| match what {
                Ask::Place(p) => (r.request, r.place) = (HMI_REQUEST_GOTO, Name::new(p)),
                Ask::Description(t) => (r.request, r.text) = (HMI_REQUEST_DESCRIBE, Text::new(t)),
                Ask::Cancel => r.request = HMI_REQUEST_CANCEL,
            })
            .map_err(e)?;
        std::thread::sleep(Duration::from_millis(50));
        route.drain(|_| {}).map_err(e)?;
        let Some(r) = route.get().filter(|r| r.header.stamp_ns > now) else {
            continue;
        };
        if let Some(answer) = answer(&what, r, before) {
            return answer.map(|said| println!("{said}"));
        }
    }
    Err("no answer on nav/route: is the hmi running with a floor plan?".into())
}

/// The hmi's answer (what to tell the user), once it has one for this request.
fn answer(what: &Ask, r: &RouteStatus, before: u32) -> Option<Result<String, String>> {
    let place = r.place.as_str();
    let answered = |s: String| Some(Ok(s));
    match (what, r.state) {
        (Ask::Cancel, ROUTE_CANCELLED) => answered("cancelled: the chair stops".into()),
        (Ask::Cancel, _) => None,
        _ if r.journey == before => None,
        (_, ROUTE_UNKNOWN_PLACE) => {
            Some(Err(format!("no place named `{place}` on this floor plan")))
        }
        (_, ROUTE_UNREACHABLE) => Some(Err(format!(
            "`{place}` cannot be reached from where the chair is"
        ))),
        (_, ROUTE_NOT_UNDERSTOOD) => Some(Err(r.note.as_str().to_string())),
        (_, ROUTE_NOT_LOCALISED) => answered(format!(
            "`{place}`: waiting — the chair does not know where it is on the map"
        )),
        // A description is driving once its target is found (the note says where).
        (Ask::Description(_), _) if r.note.as_str().is_empty() => None,
        (Ask::Description(_), _) => answered(format!(
            "driving to {place}: {}; {} targets, {:.1} m to go",
            r.note.as_str(),
            r.targets,
            r.remaining_m
        )),
        _ => answered(format!(
            "driving to `{place}`: {} targets, {:.1} m to go",
            r.targets, r.remaining_m
        )),
    }
}
