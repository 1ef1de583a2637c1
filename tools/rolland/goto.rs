//! `rolland goto PLACE --run-id ID`: asks the running set's hmi to drive to a named place,
//! and waits for its answer on `nav/route` (under way, or why not).

use rolland_messages::*;
use rolland_runtime::monotonic_ns;
use std::time::Duration;

/// Sends the journey (or, with `cancel`, ends it); the state the hmi answered with.
pub fn goto(place: Option<&str>, run_id: &str) -> Result<(), String> {
    if let Some(p) = place.filter(|p| p.len() > NAME_LEN || p.trim().is_empty()) {
        return Err(format!("`{p}`: a place name is 1 to {NAME_LEN} bytes"));
    }
    let ipc = crate::attach::attach(run_id, "goto")?;
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut route = ipc.subscriber(topics::NAV_ROUTE).map_err(e)?;
    let mut request = ipc.publisher(topics::HMI_REQUEST).map_err(e)?;
    route.drain(|_| {}).map_err(e)?;
    let before = route.get().map_or(0, |r| r.journey);
    let now = monotonic_ns();
    let deadline = now + 3_000_000_000;
    while monotonic_ns() < deadline {
        // Published until heard: a subscriber may connect after the first sample.
        request
            .publish_with(now, now, |r| match place {
                Some(p) => (r.request, r.place) = (HMI_REQUEST_GOTO, Name::new(p)),
                None => r.request = HMI_REQUEST_CANCEL,
            })
            .map_err(e)?;
        std::thread::sleep(Duration::from_millis(50));
        route.drain(|_| {}).map_err(e)?;
        let Some(r) = route.get().filter(|r| r.header.stamp_ns > now) else {
            continue;
        };
        match (place, r.state) {
            (None, ROUTE_CANCELLED) => {
                println!("cancelled: the chair stops");
                return Ok(());
            }
            (Some(_), _) if r.journey == before => continue,
            (Some(p), ROUTE_UNKNOWN_PLACE) => {
                return Err(format!("no place named `{p}` on this floor plan"))
            }
            (Some(p), ROUTE_UNREACHABLE) => {
                return Err(format!("`{p}` cannot be reached from where the chair is"))
            }
            (Some(p), ROUTE_NOT_LOCALISED) => {
                println!("`{p}`: waiting — the chair does not know where it is on the map");
                return Ok(());
            }
            (Some(p), _) => {
                println!(
                    "driving to `{p}`: {} targets, {:.1} m to go",
                    r.targets, r.remaining_m
                );
                return Ok(());
            }
            _ => {}
        }
    }
    Err("no answer on nav/route: is the hmi running with a floor plan?".into())
}
