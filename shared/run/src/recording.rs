//! The exact recording codec: every topic's message as JSON in its own `rolland.v2.*` schema,
//! and back. The sensor and user inputs decode back exactly (JSON keeps every f32/f64; NaN is
//! written as `null` and read back as NaN), which is what a replay needs. What a person looks
//! at in Foxglove is the other half of a recording, in Foxglove's own schemas
//! ([`crate::view`]). No I/O here: the tool writes MCAP.

use base64::Engine;
use rolland_messages::*;
use serde_json::{json, Value};

/// The schema name a topic is recorded with: the message's own type name.
pub fn schema_name(topic: &str) -> &'static str {
    match topic {
        "laser/front" | "laser/rear" => "rolland.v2.LaserScan",
        "odom" => "rolland.v2.Odometry",
        "sim/truth" => "rolland.v2.SimTruth",
        "nav/goal" => "rolland.v2.NavGoal",
        "nav/trajectory" => "rolland.v2.Trajectory",
        "grid/evidence" => "rolland.v2.EvidenceGrid",
        "grid/distance" => "rolland.v2.DistanceGrid",
        "imu/head" => "rolland.v2.HeadOrientation",
        "cmd/user" | "cmd/desired" | "cmd/safe" => "rolland.v2.VelocityCommand",
        "safety/check" => "rolland.v2.SafetyCheck",
        "supervisor/state" => "rolland.v2.SupervisorState",
        "supervisor/stop" => "rolland.v2.SupervisorStop",
        "supervisor/clear" => "rolland.v2.ClearRequest",
        "fault/inject" => "rolland.v2.FaultOrder",
        "graph/voronoi" => "rolland.v2.VoronoiGraph",
        "hmi/routes" => "rolland.v2.RouteSet",
        "hmi/status" => "rolland.v2.HmiStatus",
        "map/correction" => "rolland.v2.MapCorrection",
        "nav/route" => "rolland.v2.RouteStatus",
        "map/doors" => "rolland.v2.DoorList",
        "hmi/bci" => "rolland.v2.BciCommand",
        "eeg/window" => "rolland.v2.EegWindow",
        "laser/front/device" | "laser/rear/device" | "imu/head/device" => "rolland.v2.DeviceStatus",
        t if t.ends_with("/heartbeat") => "rolland.v2.Heartbeat",
        _ => "rolland.v2.Unknown",
    }
}

/// A JSON schema for `name` (it describes an object; the fields are the message's).
pub fn schema_json(name: &str) -> Vec<u8> {
    json!({ "$schema": "https://json-schema.org/draft/2020-12/schema", "title": name, "type": "object" })
        .to_string()
        .into_bytes()
}

fn header(h: &Header) -> Value {
    json!({ "seq": h.seq, "stamp_ns": h.stamp_ns, "origin_ns": h.origin_ns })
}

fn pose(p: &Pose2) -> Value {
    json!({ "x": p.x, "y": p.y, "theta": p.theta })
}

fn bytes(v: Value) -> Vec<u8> {
    v.to_string().into_bytes()
}

pub fn laser(s: &LaserScan) -> Vec<u8> {
    let n = (s.beam_count as usize).min(MAX_BEAMS);
    bytes(json!({
        "header": header(&s.header), "scanner": s.scanner, "beam_count": s.beam_count,
        "angle_min": s.angle_min, "angle_increment": s.angle_increment,
        "range_max": s.range_max, "ranges": &s.ranges[..n]
    }))
}

pub fn odometry(o: &Odometry) -> Vec<u8> {
    bytes(json!({
        "header": header(&o.header), "pose": pose(&o.pose), "v": o.v, "omega": o.omega,
        "flags": o.flags, "cmd_stamp_ns": o.cmd_stamp_ns
    }))
}

pub fn truth(t: &SimTruth) -> Vec<u8> {
    bytes(json!({
        "header": header(&t.header), "pose": pose(&t.pose), "v": t.v, "omega": t.omega,
        "distance_m": t.distance_m, "min_clearance_m": t.min_clearance_m,
        "clearance_m": t.clearance_m, "collisions": t.collisions, "in_collision": t.in_collision,
        "bci_light": t.bci_light, "wrong_choices": t.wrong_choices
    }))
}

pub fn goal(g: &NavGoal) -> Vec<u8> {
    bytes(json!({
        "header": header(&g.header), "pose": pose(&g.pose), "goal_id": g.goal_id,
        "active": g.active, "speed": g.speed
    }))
}

pub fn trajectory(t: &Trajectory) -> Vec<u8> {
    let pts = &t.points[..(t.count as usize).min(MAX_TRAJECTORY_POINTS)];
    bytes(json!({
        "header": header(&t.header), "goal_id": t.goal_id, "status": t.status,
        "count": t.count, "duration_s": t.duration_s, "activity": t.activity,
        "stalled_s": t.stalled_s,
        "x": pts.iter().map(|p| p.x).collect::<Vec<_>>(),
        "y": pts.iter().map(|p| p.y).collect::<Vec<_>>(),
        "theta": pts.iter().map(|p| p.theta).collect::<Vec<_>>(),
        "v": pts.iter().map(|p| p.v).collect::<Vec<_>>(),
        "omega": pts.iter().map(|p| p.omega).collect::<Vec<_>>()
    }))
}

pub fn map_correction(c: &MapCorrection) -> Vec<u8> {
    bytes(json!({
        "header": header(&c.header), "correction": pose(&c.correction), "pose": pose(&c.pose),
        "spread_m": c.spread_m, "spread_theta": c.spread_theta, "fit": c.fit,
        "particles": c.particles, "status": c.status
    }))
}

pub fn route_status(r: &RouteStatus) -> Vec<u8> {
    bytes(json!({
        "header": header(&r.header), "state": r.state, "target": r.target,
        "targets": r.targets, "replans": r.replans, "journey": r.journey,
        "place": r.place.as_str(), "remaining_m": r.remaining_m, "note": r.note.as_str()
    }))
}

pub fn door_list(d: &DoorList) -> Vec<u8> {
    let doors = &d.doors[..(d.count as usize).min(MAX_DOORS)];
    bytes(json!({
        "header": header(&d.header), "count": d.count,
        "doors": doors.iter().map(|f| json!({ "x": f.x, "y": f.y, "width_m": f.width_m,
            "sightings": f.sightings, "annotated": f.annotated })).collect::<Vec<_>>()
    }))
}

pub fn hmi_status(h: &HmiStatus) -> Vec<u8> {
    bytes(json!({
        "header": header(&h.header), "input": h.input, "state": h.state,
        "calibration_phase": h.calibration_phase, "calibration_refused": h.calibration_refused,
        "tracker_fault": h.tracker_fault, "calibration_progress": h.calibration_progress,
        "v": h.v, "omega": h.omega, "gaze_x": h.gaze_x, "gaze_y": h.gaze_y, "dwell": h.dwell,
        "goal_id": h.goal_id, "goal_active": h.goal_active, "direction": h.direction,
        "directions": h.directions, "highlighted": h.highlighted.as_str(),
        "chosen": h.chosen.as_str(), "choice_note": h.choice_note,
        "choice_command": h.choice_command, "choice_commands": h.choice_commands,
        "bci_command": h.bci_command
    }))
}

pub fn bci_command(b: &BciCommand) -> Vec<u8> {
    bytes(json!({
        "header": header(&b.header), "command": b.command, "frequency_hz": b.frequency_hz,
        "statistic": b.statistic, "threshold": b.threshold, "block": b.block
    }))
}

/// An EEG window: its samples in use as little-endian f32, base64 (`count × channels`, by
/// time then channel).
pub fn eeg_window(w: &EegWindow) -> Vec<u8> {
    let (count, ch) = (
        (w.count as usize).min(EEG_WINDOW_SAMPLES),
        (w.channels as usize).min(MAX_EEG_CHANNELS),
    );
    let mut raw = Vec::with_capacity(count * ch * 4);
    for i in 0..count {
        for v in &w.samples[i * MAX_EEG_CHANNELS..i * MAX_EEG_CHANNELS + ch] {
            raw.extend_from_slice(&v.to_le_bytes());
        }
    }
    bytes(json!({
        "header": header(&w.header), "sample_rate_hz": w.sample_rate_hz, "channels": w.channels,
        "count": w.count, "end_index": w.end_index,
        "samples_f32le": base64::engine::general_purpose::STANDARD.encode(raw)
    }))
}

/// A grid as a PNG image, north (+y) up: image row 0 is the grid's last row.
fn png(side: usize, depth: png::BitDepth, row: impl Fn(usize, &mut Vec<u8>)) -> Vec<u8> {
    let mut out = Vec::new();
    let mut data = Vec::new();
    for r in (0..side).rev() {
        row(r, &mut data);
    }
    let mut enc = png::Encoder::new(&mut out, side as u32, side as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(depth);
    // A failing encoder on an in-memory buffer of the right size cannot happen; an empty
    // image would still decode as "no data" rather than lie.
    if let Ok(mut w) = enc.write_header() {
        let _ = w.write_image_data(&data);
    }
    out
}

/// A grid's fields with its cells as a base64 PNG under `png`.
fn image(png: Vec<u8>, mut fields: Value) -> Vec<u8> {
    fields["png"] = Value::String(base64::engine::general_purpose::STANDARD.encode(png));
    bytes(fields)
}

pub fn evidence_grid(g: &EvidenceGrid) -> Vec<u8> {
    let side = (g.side as usize).min(GRID_SIDE);
    let img = png(side, png::BitDepth::Eight, |r, out| {
        out.extend_from_slice(&g.cells[r * side..(r + 1) * side])
    });
    image(
        img,
        json!({ "header": header(&g.header), "origin_x": g.origin_x, "origin_y": g.origin_y,
                "resolution": g.resolution, "side": g.side, "occupied_from": EVIDENCE_OCCUPIED }),
    )
}

/// The distance grid as a 16-bit image of millimetres (its nearest-cell array is derived data
/// and not recorded).
pub fn distance_grid(g: &DistanceGrid) -> Vec<u8> {
    let side = (g.side as usize).min(GRID_SIDE);
    let img = png(side, png::BitDepth::Sixteen, |r, out| {
        for &mm in &g.cells_mm[r * side..(r + 1) * side] {
            out.extend_from_slice(&mm.to_be_bytes());
        }
    });
    image(
        img,
        json!({ "header": header(&g.header), "origin_x": g.origin_x, "origin_y": g.origin_y,
                "resolution": g.resolution, "side": g.side, "unit": "mm" }),
    )
}

pub fn head(h: &HeadOrientation) -> Vec<u8> {
    bytes(json!({ "header": header(&h.header), "roll": h.roll, "pitch": h.pitch, "yaw": h.yaw }))
}

pub fn command(c: &VelocityCommand) -> Vec<u8> {
    bytes(
        json!({ "header": header(&c.header), "v": c.v, "omega": c.omega, "limited_by": c.limited_by }),
    )
}

pub fn safety_check(c: &SafetyCheck) -> Vec<u8> {
    bytes(json!({
        "header": header(&c.header), "requested_v": c.requested_v,
        "requested_omega": c.requested_omega, "permitted_v": c.permitted_v,
        "permitted_omega": c.permitted_omega, "limited_by": c.limited_by, "verdict": c.verdict,
        "cells_hit": c.cells_hit, "stale_inputs": c.stale_inputs,
        "nearest_hit_m": c.nearest_hit_m.is_finite().then_some(c.nearest_hit_m),
        "stop_time_s": c.stop_time_s, "stop_distance_m": c.stop_distance_m,
        "input_seqs": c.input_seqs, "memory": memory_json(&c.memory)
    }))
}

fn memory_json(m: &SafetyMemory) -> Value {
    let p = &m.last_odom_pose;
    json!({ "v": m.v, "omega": m.omega, "hold_scale": m.hold_scale,
            "clear_streak": m.clear_streak, "last_ns": m.last_ns, "seen": m.seen,
            "last_odom_seq": m.last_odom_seq, "last_odom_stamp_ns": m.last_odom_stamp_ns,
            "last_odom_pose": [p.x, p.y, p.theta],
            "odom_suspect_until_ns": m.odom_suspect_until_ns })
}

fn stop_json(s: &SupervisorStop) -> Value {
    json!({ "header": header(&s.header), "stop": s.stop, "cause": cause_name(s.cause),
            "cause_code": s.cause, "process": s.process.as_str(), "since_ns": s.since_ns })
}

pub fn supervisor_stop(s: &SupervisorStop) -> Vec<u8> {
    bytes(stop_json(s))
}

pub fn supervisor_state(s: &SupervisorState) -> Vec<u8> {
    let procs: Vec<Value> = s
        .processes
        .iter()
        .take((s.count as usize).min(MAX_PROCESSES))
        .map(|p| {
            json!({ "name": p.name.as_str(), "state": p.state, "critical": p.critical, "pid": p.pid,
                    "restarts": p.restarts, "cycles": p.cycles, "last_exec_ns": p.last_exec_ns,
                    "exec_max_ns": p.exec_max_ns, "overruns": p.overruns })
        })
        .collect();
    bytes(json!({ "header": header(&s.header), "stop": stop_json(&s.stop), "processes": procs }))
}

pub fn heartbeat(h: &Heartbeat) -> Vec<u8> {
    bytes(json!({
        "header": header(&h.header), "process": h.process.as_str(), "pid": h.pid,
        "rt_refused": h.rt_refused, "cycles": h.cycles, "period_ns": h.period_ns,
        "deadline_ns": h.deadline_ns, "exec_ns": h.exec_ns, "exec_max_ns": h.exec_max_ns,
        "jitter_ns": h.jitter_ns, "jitter_max_ns": h.jitter_max_ns, "overruns": h.overruns,
        "consecutive_overruns": h.consecutive_overruns, "step_errors": h.step_errors,
        "phase": if h.phase == PHASE_STARTING { "starting" } else { "cycling" }
    }))
}

pub fn clear_request(c: &ClearRequest) -> Vec<u8> {
    bytes(json!({ "header": header(&c.header), "requester_pid": c.requester_pid }))
}

pub fn fault_order(o: &FaultOrder) -> Vec<u8> {
    bytes(json!({
        "header": header(&o.header), "kind": fault_kind_name(o.kind), "process": o.process.as_str(),
        "topic": o.topic.as_str(), "fraction": o.fraction, "delay_ns": o.delay_ns,
        "magnitude": o.magnitude, "until_ns": o.until_ns
    }))
}

/// The Voronoi graph, whole.
pub fn graph(g: &VoronoiGraph) -> Vec<u8> {
    let nodes = &g.nodes[..(g.node_count as usize).min(MAX_GRAPH_NODES)];
    let edges = &g.edges[..(g.edge_count as usize).min(MAX_GRAPH_EDGES)];
    bytes(json!({
        "header": header(&g.header), "node_count": g.node_count, "edge_count": g.edge_count,
        "nodes": nodes.iter().map(|n| json!({ "x": n.x, "y": n.y, "clearance": n.clearance,
            "degree": n.degree, "frontier": n.frontier })).collect::<Vec<_>>(),
        "edges": edges.iter().map(|e| json!({ "from": e.from, "to": e.to, "length": e.length,
            "min_clearance": e.min_clearance })).collect::<Vec<_>>()
    }))
}

pub fn routes(r: &RouteSet) -> Vec<u8> {
    let routes = &r.routes[..(r.count as usize).min(MAX_ROUTES)];
    bytes(json!({
        "header": header(&r.header), "count": r.count,
        "routes": routes.iter().map(|o| json!({ "name": o.name.as_str(),
            "target": pose(&o.target), "length": o.length, "frontier": o.frontier,
            "points": o.points[..(o.point_count as usize).min(MAX_ROUTE_POINTS)] })).collect::<Vec<_>>()
    }))
}

// ---- decoding (the inputs a replay publishes) ----

/// Why a recorded message could not be decoded: the topic and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{topic}: field `{field}`: {message}")]
pub struct DecodeError {
    pub topic: String,
    pub field: String,
    pub message: String,
}

struct Fields<'a> {
    topic: &'a str,
    v: Value,
}

impl<'a> Fields<'a> {
    fn parse(topic: &'a str, data: &[u8]) -> Result<Self, DecodeError> {
        let v = serde_json::from_slice(data).map_err(|e| DecodeError {
            topic: topic.into(),
            field: "(message)".into(),
            message: e.to_string(),
        })?;
        Ok(Self { topic, v })
    }

    fn at(&self, path: &str) -> Result<&Value, DecodeError> {
        path.split('.')
            .try_fold(&self.v, |v, k| v.get(k))
            .ok_or_else(|| self.bad(path, "missing"))
    }

    fn bad(&self, path: &str, message: &str) -> DecodeError {
        DecodeError {
            topic: self.topic.into(),
            field: path.into(),
            message: message.into(),
        }
    }

    /// A number; `null` is NaN (how JSON carries a non-finite value).
    fn f64(&self, path: &str) -> Result<f64, DecodeError> {
        let v = self.at(path)?;
        if v.is_null() {
            return Ok(f64::NAN);
        }
        v.as_f64().ok_or_else(|| self.bad(path, "not a number"))
    }

    fn u64(&self, path: &str) -> Result<u64, DecodeError> {
        self.at(path)?
            .as_u64()
            .ok_or_else(|| self.bad(path, "not an unsigned integer"))
    }

    fn u32(&self, path: &str) -> Result<u32, DecodeError> {
        u32::try_from(self.u64(path)?).map_err(|_| self.bad(path, "out of range"))
    }

    fn u64s<const N: usize>(&self, path: &str) -> Result<[u64; N], DecodeError> {
        let mut out = [0u64; N];
        let a = self.at(path)?.as_array().filter(|a| a.len() == N);
        let a = a.ok_or_else(|| self.bad(path, "not an array of the right length"))?;
        for (o, v) in out.iter_mut().zip(a) {
            *o = v
                .as_u64()
                .ok_or_else(|| self.bad(path, "not an unsigned integer"))?;
        }
        Ok(out)
    }

    fn f64s<const N: usize>(&self, path: &str) -> Result<[f64; N], DecodeError> {
        let mut out = [0f64; N];
        let a = self.at(path)?.as_array().filter(|a| a.len() == N);
        let a = a.ok_or_else(|| self.bad(path, "not an array of the right length"))?;
        for (o, v) in out.iter_mut().zip(a) {
            *o = if v.is_null() {
                f64::NAN
            } else {
                v.as_f64().ok_or_else(|| self.bad(path, "not a number"))?
            };
        }
        Ok(out)
    }

    fn pose(&self, path: &str) -> Result<Pose2, DecodeError> {
        Ok(Pose2::new(
            self.f64(&format!("{path}.x"))?,
            self.f64(&format!("{path}.y"))?,
            self.f64(&format!("{path}.theta"))?,
        ))
    }

    fn header(&self, path: &str) -> Result<Header, DecodeError> {
        Ok(Header {
            seq: self.u64(&format!("{path}.seq"))?,
            stamp_ns: self.u64(&format!("{path}.stamp_ns"))?,
            origin_ns: self.u64(&format!("{path}.origin_ns"))?,
        })
    }
}

pub fn decode_laser(data: &[u8], out: &mut LaserScan) -> Result<(), DecodeError> {
    let f = Fields::parse("laser", data)?;
    out.header = f.header("header")?;
    out.scanner = f.u32("scanner")?;
    out.beam_count = f.u32("beam_count")?;
    out.angle_min = f.f64("angle_min")? as f32;
    out.angle_increment = f.f64("angle_increment")? as f32;
    out.range_max = f.f64("range_max")? as f32;
    let ranges = f
        .at("ranges")?
        .as_array()
        .ok_or_else(|| f.bad("ranges", "not an array"))?;
    if ranges.len() > MAX_BEAMS || ranges.len() != out.beam_count as usize {
        return Err(f.bad("ranges", "length differs from beam_count or exceeds 528"));
    }
    for (o, r) in out.ranges.iter_mut().zip(ranges) {
        *o = if r.is_null() {
            f32::NAN
        } else {
            r.as_f64().ok_or_else(|| f.bad("ranges", "not a number"))? as f32
        };
    }
    Ok(())
}

pub fn decode_odometry(data: &[u8]) -> Result<Odometry, DecodeError> {
    let f = Fields::parse("odom", data)?;
    Ok(Odometry {
        header: f.header("header")?,
        pose: f.pose("pose")?,
        v: f.f64("v")?,
        omega: f.f64("omega")?,
        flags: f.u32("flags")?,
        _pad: 0,
        cmd_stamp_ns: f.u64("cmd_stamp_ns")?,
    })
}

pub fn decode_head(data: &[u8]) -> Result<HeadOrientation, DecodeError> {
    let f = Fields::parse("imu/head", data)?;
    Ok(HeadOrientation {
        header: f.header("header")?,
        roll: f.f64("roll")?,
        pitch: f.f64("pitch")?,
        yaw: f.f64("yaw")?,
    })
}

pub fn decode_command(data: &[u8]) -> Result<VelocityCommand, DecodeError> {
    let f = Fields::parse("cmd", data)?;
    Ok(VelocityCommand {
        header: f.header("header")?,
        v: f.f64("v")?,
        omega: f.f64("omega")?,
        limited_by: f.u32("limited_by")?,
        _pad: 0,
    })
}

pub fn decode_goal(data: &[u8]) -> Result<NavGoal, DecodeError> {
    let f = Fields::parse("nav/goal", data)?;
    Ok(NavGoal {
        header: f.header("header")?,
        pose: f.pose("pose")?,
        goal_id: f.u32("goal_id")?,
        active: f.u32("active")?,
        speed: f.f64("speed")?,
    })
}

/// A recorded safety check, whole (what a deterministic replay compares with).
pub fn decode_safety_check(data: &[u8]) -> Result<SafetyCheck, DecodeError> {
    let f = Fields::parse("safety/check", data)?;
    let nearest = f.f64("nearest_hit_m")?;
    Ok(SafetyCheck {
        header: f.header("header")?,
        requested_v: f.f64("requested_v")?,
        requested_omega: f.f64("requested_omega")?,
        permitted_v: f.f64("permitted_v")?,
        permitted_omega: f.f64("permitted_omega")?,
        limited_by: f.u32("limited_by")?,
        verdict: f.u32("verdict")?,
        cells_hit: f.u32("cells_hit")?,
        stale_inputs: f.u32("stale_inputs")?,
        // Written as null when infinite (JSON has no ∞); it never is NaN.
        nearest_hit_m: if nearest.is_nan() {
            f64::INFINITY
        } else {
            nearest
        },
        stop_time_s: f.f64("stop_time_s")?,
        stop_distance_m: f.f64("stop_distance_m")?,
        input_seqs: f.u64s::<4>("input_seqs")?,
        memory: decode_memory(&f)?,
    })
}

fn decode_memory(f: &Fields) -> Result<SafetyMemory, DecodeError> {
    let [x, y, theta] = f.f64s::<3>("memory.last_odom_pose")?;
    Ok(SafetyMemory {
        v: f.f64("memory.v")?,
        omega: f.f64("memory.omega")?,
        hold_scale: f.f64("memory.hold_scale")?,
        clear_streak: f.u32("memory.clear_streak")?,
        _pad: 0,
        last_ns: f.u64("memory.last_ns")?,
        seen: f.u64s::<3>("memory.seen")?,
        last_odom_seq: f.u64("memory.last_odom_seq")?,
        last_odom_stamp_ns: f.u64("memory.last_odom_stamp_ns")?,
        last_odom_pose: Pose2::new(x, y, theta),
        odom_suspect_until_ns: f.u64("memory.odom_suspect_until_ns")?,
    })
}

/// A recorded supervisor stop order.
pub fn decode_stop(data: &[u8]) -> Result<SupervisorStop, DecodeError> {
    let f = Fields::parse("supervisor/stop", data)?;
    let process = f.at("process")?.as_str().unwrap_or_default();
    Ok(SupervisorStop {
        header: f.header("header")?,
        stop: f.u32("stop")?,
        cause: f.u32("cause_code")?,
        process: Name::new(process),
        since_ns: f.u64("since_ns")?,
    })
}

/// A recorded evidence grid, into `out` (its PNG decoded: row 0 of the image is the grid's
/// last row).
pub fn decode_evidence_grid(data: &[u8], out: &mut EvidenceGrid) -> Result<(), DecodeError> {
    let f = Fields::parse("grid/evidence", data)?;
    out.header = f.header("header")?;
    out.origin_x = f.f64("origin_x")?;
    out.origin_y = f.f64("origin_y")?;
    out.resolution = f.f64("resolution")? as f32;
    out.side = f.u32("side")?;
    let side = out.side as usize;
    if side > GRID_SIDE {
        return Err(f.bad("side", "larger than the grid"));
    }
    let text = f
        .at("png")?
        .as_str()
        .ok_or_else(|| f.bad("png", "not a string"))?;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(text)
        .map_err(|e| f.bad("png", &e.to_string()))?;
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .map_err(|e| f.bad("png", &e.to_string()))?;
    let mut pixels = vec![0u8; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut pixels)
        .map_err(|e| f.bad("png", &e.to_string()))?;
    if (info.width as usize, info.height as usize) != (side, side) || info.line_size != side {
        return Err(f.bad("png", "not a side × side 8-bit image"));
    }
    for (r, row) in pixels.chunks_exact(side).take(side).enumerate() {
        let at = (side - 1 - r) * side;
        out.cells[at..at + side].copy_from_slice(row);
    }
    Ok(())
}

/// `(stamp_ns, verdict)` of a recorded safety check.
pub fn decode_verdict(data: &[u8]) -> Result<(u64, u32), DecodeError> {
    let f = Fields::parse("safety/check", data)?;
    Ok((f.u64("header.stamp_ns")?, f.u32("verdict")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_round_trip_exactly_with_nan() {
        let mut s = LaserScan::boxed();
        s.header = Header {
            seq: 3,
            stamp_ns: 123_456_789_012,
            origin_ns: 123_456_789_012,
        };
        s.scanner = SCANNER_REAR;
        s.beam_count = 528;
        s.angle_min = -1.658_063;
        s.angle_increment = 0.006_29;
        s.range_max = 50.0;
        for (i, r) in s.ranges.iter_mut().enumerate() {
            *r = 0.1 + i as f32 * 0.013_7;
        }
        s.ranges[7] = f32::NAN;
        let mut back = LaserScan::boxed();
        decode_laser(&laser(&s), &mut back).unwrap();
        assert_eq!(back.header, s.header);
        assert!(back.ranges[7].is_nan());
        back.ranges[7] = 0.0;
        s.ranges[7] = 0.0;
        assert_eq!(back.ranges, s.ranges);
        assert_eq!(
            (back.angle_min, back.angle_increment),
            (s.angle_min, s.angle_increment)
        );

        let o = Odometry {
            header: Header {
                seq: 9,
                stamp_ns: 5,
                origin_ns: 5,
            },
            pose: Pose2::new(1.234_567_891_2, -0.1, 0.3),
            v: 0.8,
            omega: -0.01,
            flags: 2,
            _pad: 0,
            cmd_stamp_ns: 4,
        };
        let b = decode_odometry(&odometry(&o)).unwrap();
        assert_eq!(
            (b.pose, b.v, b.omega, b.flags, b.cmd_stamp_ns),
            (o.pose, o.v, o.omega, o.flags, o.cmd_stamp_ns)
        );
        let c = VelocityCommand {
            v: f64::NAN,
            omega: 0.5,
            ..Default::default()
        };
        let b = decode_command(&command(&c)).unwrap();
        assert!(b.v.is_nan() && b.omega == 0.5);
    }

    #[test]
    fn a_broken_message_names_the_field() {
        let e =
            decode_odometry(br#"{"header":{"seq":1,"stamp_ns":2,"origin_ns":2},"pose":{"x":"a"}}"#)
                .unwrap_err();
        assert_eq!((e.topic.as_str(), e.field.as_str()), ("odom", "pose.x"));
        let mut s = LaserScan::boxed();
        assert!(decode_laser(b"not json", &mut s).is_err());
    }

    #[test]
    fn grids_are_png_images() {
        let mut g = EvidenceGrid::boxed();
        g.side = GRID_SIDE as u32;
        g.cells[0] = 255;
        let v: Value = serde_json::from_slice(&evidence_grid(&g)).unwrap();
        let png = base64::engine::general_purpose::STANDARD
            .decode(v["png"].as_str().unwrap())
            .unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(png));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (300, 300));
        // Grid cell (0, 0) is the south-west corner: the image's bottom-left pixel.
        assert_eq!(buf[299 * 300], 255);
        assert_eq!(buf[0], 0);
    }
}
