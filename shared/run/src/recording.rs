//! The recording codec: every topic's payload as JSON that Foxglove shows, and back.
//!
//! Where Foxglove has a schema for the kind of data, the message uses it (schema names
//! `foxglove.LaserScan`, `foxglove.PoseInFrame`, `foxglove.PosesInFrame`,
//! `foxglove.CompressedImage` for the grids as PNG images, north up), with the Rolland fields
//! beside them under `rolland` (header with `seq`, `stamp_ns`, `origin_ns`, and what the
//! Foxglove schema has no place for); the rest use their own `rolland.v2.*` schema. The sensor
//! and user inputs decode back exactly (JSON keeps every f32/f64; NaN is written as `null`
//! and read back as NaN), which is what a replay needs. No I/O here: the tool writes MCAP.

use base64::Engine;
use rolland_messages::*;
use serde_json::{json, Value};

/// The schema name a topic is recorded with.
pub fn schema_name(topic: &str) -> &'static str {
    match topic {
        "laser/front" | "laser/rear" => "foxglove.LaserScan",
        "odom" | "sim/truth" | "nav/goal" => "foxglove.PoseInFrame",
        "nav/trajectory" => "foxglove.PosesInFrame",
        "grid/evidence" | "grid/distance" => "foxglove.CompressedImage",
        "imu/head" => "rolland.v2.HeadOrientation",
        "cmd/user" | "cmd/desired" | "cmd/safe" => "rolland.v2.VelocityCommand",
        "safety/check" => "rolland.v2.SafetyCheck",
        "supervisor/state" => "rolland.v2.SupervisorState",
        "supervisor/stop" => "rolland.v2.SupervisorStop",
        "supervisor/clear" => "rolland.v2.ClearRequest",
        "fault/inject" => "rolland.v2.FaultOrder",
        "graph/voronoi" => "rolland.v2.VoronoiGraph",
        "hmi/routes" => "rolland.v2.RouteSet",
        t if t.ends_with("/heartbeat") => "rolland.v2.Heartbeat",
        _ => "rolland.v2.Unknown",
    }
}

/// A JSON schema for `name` (Foxglove recognises its own by name; ours describe the object).
pub fn schema_json(name: &str) -> Vec<u8> {
    json!({ "$schema": "https://json-schema.org/draft/2020-12/schema", "title": name, "type": "object" })
        .to_string()
        .into_bytes()
}

fn time(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn header(h: &Header) -> Value {
    json!({ "seq": h.seq, "stamp_ns": h.stamp_ns, "origin_ns": h.origin_ns })
}

fn pose3(x: f64, y: f64, theta: f64) -> Value {
    json!({
        "position": { "x": x, "y": y, "z": 0.0 },
        "orientation": { "x": 0.0, "y": 0.0, "z": (theta / 2.0).sin(), "w": (theta / 2.0).cos() }
    })
}

fn bytes(v: Value) -> Vec<u8> {
    v.to_string().into_bytes()
}

pub fn laser(s: &LaserScan, mount: [f64; 3]) -> Vec<u8> {
    let n = (s.beam_count as usize).min(MAX_BEAMS);
    let frame = if s.scanner == SCANNER_FRONT {
        "laser_front"
    } else {
        "laser_rear"
    };
    bytes(json!({
        "timestamp": time(s.header.stamp_ns),
        // Placed in base_link by its mounting pose, so the 3D panel draws it on the chair.
        "frame_id": "base_link",
        "pose": pose3(mount[0], mount[1], mount[2]),
        "start_angle": s.angle_min,
        "end_angle": s.angle_min + s.angle_increment * (n.max(1) - 1) as f32,
        "ranges": &s.ranges[..n],
        "intensities": [],
        "rolland": {
            "header": header(&s.header), "scanner": s.scanner, "frame": frame,
            "beam_count": s.beam_count, "angle_min": s.angle_min,
            "angle_increment": s.angle_increment, "range_max": s.range_max
        }
    }))
}

pub fn odometry(o: &Odometry) -> Vec<u8> {
    bytes(json!({
        "timestamp": time(o.header.stamp_ns), "frame_id": "odom",
        "pose": pose3(o.pose.x, o.pose.y, o.pose.theta),
        "rolland": {
            "header": header(&o.header), "x": o.pose.x, "y": o.pose.y, "theta": o.pose.theta,
            "v": o.v, "omega": o.omega, "flags": o.flags, "cmd_stamp_ns": o.cmd_stamp_ns
        }
    }))
}

pub fn truth(t: &SimTruth) -> Vec<u8> {
    bytes(json!({
        "timestamp": time(t.header.stamp_ns), "frame_id": "map",
        "pose": pose3(t.pose.x, t.pose.y, t.pose.theta),
        "rolland": {
            "header": header(&t.header), "v": t.v, "omega": t.omega, "distance_m": t.distance_m,
            "min_clearance_m": t.min_clearance_m, "clearance_m": t.clearance_m,
            "collisions": t.collisions, "in_collision": t.in_collision
        }
    }))
}

pub fn goal(g: &NavGoal) -> Vec<u8> {
    bytes(json!({
        "timestamp": time(g.header.stamp_ns), "frame_id": "odom",
        "pose": pose3(g.pose.x, g.pose.y, g.pose.theta),
        "rolland": {
            "header": header(&g.header), "x": g.pose.x, "y": g.pose.y, "theta": g.pose.theta,
            "goal_id": g.goal_id, "active": g.active, "speed": g.speed
        }
    }))
}

pub fn trajectory(t: &Trajectory) -> Vec<u8> {
    let pts = &t.points[..(t.count as usize).min(MAX_TRAJECTORY_POINTS)];
    bytes(json!({
        "timestamp": time(t.header.stamp_ns), "frame_id": "odom",
        "poses": pts.iter().map(|p| pose3(p.x, p.y, p.theta)).collect::<Vec<_>>(),
        "rolland": {
            "header": header(&t.header), "goal_id": t.goal_id, "status": t.status,
            "count": t.count, "duration_s": t.duration_s, "activity": t.activity,
            "stalled_s": t.stalled_s,
            "v": pts.iter().map(|p| p.v).collect::<Vec<_>>(),
            "omega": pts.iter().map(|p| p.omega).collect::<Vec<_>>()
        }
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

fn image(h: &Header, png: Vec<u8>, extra: Value) -> Vec<u8> {
    bytes(json!({
        "timestamp": time(h.stamp_ns), "frame_id": "odom", "format": "png",
        "data": base64::engine::general_purpose::STANDARD.encode(png),
        "rolland": extra
    }))
}

pub fn evidence_grid(g: &EvidenceGrid) -> Vec<u8> {
    let side = (g.side as usize).min(GRID_SIDE);
    let img = png(side, png::BitDepth::Eight, |r, out| {
        out.extend_from_slice(&g.cells[r * side..(r + 1) * side])
    });
    image(
        &g.header,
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
        &g.header,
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

/// Only the header and counts: neither is published by any process yet.
pub fn graph(g: &VoronoiGraph) -> Vec<u8> {
    bytes(
        json!({ "header": header(&g.header), "node_count": g.node_count, "edge_count": g.edge_count }),
    )
}

pub fn routes(r: &RouteSet) -> Vec<u8> {
    bytes(json!({ "header": header(&r.header), "count": r.count }))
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
    out.header = f.header("rolland.header")?;
    out.scanner = f.u32("rolland.scanner")?;
    out.beam_count = f.u32("rolland.beam_count")?;
    out.angle_min = f.f64("rolland.angle_min")? as f32;
    out.angle_increment = f.f64("rolland.angle_increment")? as f32;
    out.range_max = f.f64("rolland.range_max")? as f32;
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
        header: f.header("rolland.header")?,
        pose: Pose2::new(
            f.f64("rolland.x")?,
            f.f64("rolland.y")?,
            f.f64("rolland.theta")?,
        ),
        v: f.f64("rolland.v")?,
        omega: f.f64("rolland.omega")?,
        flags: f.u32("rolland.flags")?,
        _pad: 0,
        cmd_stamp_ns: f.u64("rolland.cmd_stamp_ns")?,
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
        header: f.header("rolland.header")?,
        pose: Pose2::new(
            f.f64("rolland.x")?,
            f.f64("rolland.y")?,
            f.f64("rolland.theta")?,
        ),
        goal_id: f.u32("rolland.goal_id")?,
        active: f.u32("rolland.active")?,
        speed: f.f64("rolland.speed")?,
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
    out.header = f.header("rolland.header")?;
    out.origin_x = f.f64("rolland.origin_x")?;
    out.origin_y = f.f64("rolland.origin_y")?;
    out.resolution = f.f64("rolland.resolution")? as f32;
    out.side = f.u32("rolland.side")?;
    let side = out.side as usize;
    if side > GRID_SIDE {
        return Err(f.bad("rolland.side", "larger than the grid"));
    }
    let text = f
        .at("data")?
        .as_str()
        .ok_or_else(|| f.bad("data", "not a string"))?;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(text)
        .map_err(|e| f.bad("data", &e.to_string()))?;
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .map_err(|e| f.bad("data", &e.to_string()))?;
    let mut pixels = vec![0u8; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut pixels)
        .map_err(|e| f.bad("data", &e.to_string()))?;
    if (info.width as usize, info.height as usize) != (side, side) || info.line_size != side {
        return Err(f.bad("data", "not a side × side 8-bit image"));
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
        decode_laser(&laser(&s, [-0.19, 0.0, 3.0]), &mut back).unwrap();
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
        let e = decode_odometry(
            br#"{"rolland":{"header":{"seq":1,"stamp_ns":2,"origin_ns":2},"x":"a"}}"#,
        )
        .unwrap_err();
        assert_eq!((e.topic.as_str(), e.field.as_str()), ("odom", "rolland.x"));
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
            .decode(v["data"].as_str().unwrap())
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
