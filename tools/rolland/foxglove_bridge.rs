//! A running set on Foxglove channels (the SDK's `Context`): every topic and heartbeat exactly,
//! in Rolland's own JSON (`rolland_run::recording`, what a replay reads back), and the view in
//! Foxglove's schemas under `/view/…` and `/tf` (`rolland_run::view`). `rolland record` puts an
//! MCAP writer on the context, `rolland view` a WebSocket server: one bridge, two sinks.

use crate::taps::Taps;
use foxglove::messages::{FrameTransforms, Grid, LaserScan as FgScan, PoseInFrame, SceneUpdate};
use foxglove::{Channel, ChannelBuilder, Context, RawChannel, Schema};
use rolland_messages::*;
use rolland_routegraph::RouteGraph;
use rolland_run::recording as rec;
use rolland_run::view::{self, WallClock};
use rolland_runtime::{monotonic_ns, Deployment, Ipc};
use rolland_world::OccupancyMap;
use std::collections::BTreeMap;
use std::sync::Arc;

/// The view's channels, typed by Foxglove schema.
struct ViewChannels {
    scans: [Channel<FgScan>; 2],
    tf: Channel<FrameTransforms>,
    evidence: Channel<Grid>,
    distance: Channel<Grid>,
    floor_plan: Channel<Grid>,
    voronoi: Channel<SceneUpdate>,
    route_graph: Channel<SceneUpdate>,
    trajectory: Channel<SceneUpdate>,
    safety: Channel<SceneUpdate>,
    goal: Channel<PoseInFrame>,
    truth: Channel<PoseInFrame>,
    doors: Channel<SceneUpdate>,
}

impl ViewChannels {
    fn open(ctx: &Arc<Context>) -> Self {
        let b = |t: &str| ctx.channel_builder(t);
        Self {
            scans: [
                b("/view/laser/front").build(),
                b("/view/laser/rear").build(),
            ],
            tf: b("/tf").build(),
            evidence: b("/view/grid/evidence").build(),
            distance: b("/view/grid/distance").build(),
            floor_plan: b("/view/floor_plan").build(),
            voronoi: b("/view/graph/voronoi").build(),
            route_graph: b("/view/route_graph").build(),
            trajectory: b("/view/nav/trajectory").build(),
            safety: b("/view/safety").build(),
            goal: b("/view/nav/goal").build(),
            truth: b("/view/sim/truth").build(),
            doors: b("/view/map/doors").build(),
        }
    }
}

/// The floor plan and its route graph, when the scenario's world has annotations.
pub struct FloorPlan {
    pub map: OccupancyMap,
    pub graph: Option<RouteGraph>,
}

pub struct Bridge {
    taps: Taps,
    exact: BTreeMap<String, Arc<RawChannel>>,
    view: ViewChannels,
    clock: WallClock,
    mounts: [[f64; 3]; 2],
    footprint: Vec<[f64; 2]>,
    floor_plan: Option<(Grid, Option<SceneUpdate>)>,
    /// Messages logged per topic (exact channels).
    pub counts: BTreeMap<String, u64>,
}

/// Every topic a run has: the named ones and one heartbeat per process.
pub fn all_topics(processes: &[String]) -> Vec<String> {
    let mut t: Vec<String> = topics::NAMES.iter().map(|s| s.to_string()).collect();
    t.extend(processes.iter().map(|p| topics::heartbeat_service_name(p)));
    t
}

/// Wall-clock now, ns since 1970.
pub fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

impl Bridge {
    pub fn open(
        ctx: &Arc<Context>,
        ipc: &Ipc,
        deployment: &Deployment,
        processes: &[String],
        floor_plan: Option<&FloorPlan>,
    ) -> Result<Self, String> {
        let chair =
            rolland_chair::load_chair_file(&deployment.chair_path).map_err(|e| e.to_string())?;
        let mut exact = BTreeMap::new();
        for t in all_topics(processes) {
            let name = rec::schema_name(&t);
            let ch = ChannelBuilder::new(t.clone())
                .context(ctx)
                .message_encoding("json")
                .schema(Schema::new(name, "jsonschema", rec::schema_json(name)))
                .build_raw()
                .map_err(|e| format!("channel {t}: {e}"))?;
            exact.insert(t, ch);
        }
        let clock = WallClock {
            offset_ns: wall_ns() as i128 - monotonic_ns() as i128,
        };
        let floor_plan = floor_plan.map(|f| {
            let t = clock.at(monotonic_ns());
            (
                view::floor_plan(&f.map, t),
                f.graph.as_ref().map(|g| view::route_graph(g, t)),
            )
        });
        Ok(Self {
            taps: Taps::open(ipc, processes).map_err(|e| e.to_string())?,
            exact,
            view: ViewChannels::open(ctx),
            clock,
            mounts: [chair.scanners.front.pose, chair.scanners.rear.pose],
            footprint: chair.geometry.footprint.clone(),
            floor_plan,
            counts: BTreeMap::new(),
        })
    }

    /// The floor plan and route graph (static: logged at the start of a recording, and again
    /// now and then for viewers that join later).
    pub fn log_floor_plan(&self) {
        if let Some((grid, graph)) = &self.floor_plan {
            self.view.floor_plan.log(grid);
            if let Some(g) = graph {
                self.view.route_graph.log(g);
            }
        }
    }

    fn log_exact(&mut self, topic: &str, data: &[u8]) {
        if let Some(ch) = self.exact.get(topic) {
            ch.log(data);
            *self.counts.entry(topic.to_string()).or_default() += 1;
        }
    }

    /// Everything that arrived since the last call, on both kinds of channel.
    pub fn pump(&mut self) -> Result<(), String> {
        let e = |e: rolland_runtime::IpcError| e.to_string();
        let (c, v) = (self.clock, &self.view);
        let mut out: Vec<(&'static str, Vec<u8>)> = Vec::new();
        for (k, l) in self.taps.lasers.iter_mut().enumerate() {
            let topic = ["laser/front", "laser/rear"][k];
            let mount = self.mounts[k];
            l.drain(|s| {
                v.scans[k].log(&view::scan(s, mount, c));
                out.push((topic, rec::laser(s)));
            })
            .map_err(e)?;
        }
        let i = &mut self.taps;
        let tf = |t| FrameTransforms {
            transforms: vec![t],
        };
        i.odom
            .drain(|m| {
                v.tf.log(&tf(view::odom_transform(m, c)));
                out.push(("odom", rec::odometry(m)));
            })
            .map_err(e)?;
        i.correction
            .drain(|m| {
                v.tf.log(&tf(view::map_transform(m, c)));
                out.push(("map/correction", rec::map_correction(m)));
            })
            .map_err(e)?;
        i.evidence
            .drain(|m| {
                v.evidence.log(&view::evidence_grid(m, c));
                out.push(("grid/evidence", rec::evidence_grid(m)));
            })
            .map_err(e)?;
        i.distance
            .drain(|m| {
                v.distance.log(&view::distance_grid(m, c));
                out.push(("grid/distance", rec::distance_grid(m)));
            })
            .map_err(e)?;
        i.graph
            .drain(|m| {
                v.voronoi.log(&view::voronoi(m, c));
                out.push(("graph/voronoi", rec::graph(m)));
            })
            .map_err(e)?;
        i.trajectory
            .drain(|m| {
                v.trajectory.log(&view::trajectory(m, c));
                out.push(("nav/trajectory", rec::trajectory(m)));
            })
            .map_err(e)?;
        i.goal
            .drain(|m| {
                v.goal.log(&view::goal(m, c));
                out.push(("nav/goal", rec::goal(m)));
            })
            .map_err(e)?;
        i.truth
            .drain(|m| {
                v.truth.log(&view::truth(m, c));
                out.push(("sim/truth", rec::truth(m)));
            })
            .map_err(e)?;
        i.doors
            .drain(|m| {
                v.doors.log(&view::doors(m, c));
                out.push(("map/doors", rec::door_list(m)));
            })
            .map_err(e)?;
        let footprint = &self.footprint;
        i.check
            .drain(|m| {
                v.safety.log(&view::safety(m, footprint, c));
                out.push(("safety/check", rec::safety_check(m)));
            })
            .map_err(e)?;
        macro_rules! take {
            ($sub:expr, $topic:expr, $enc:path) => {
                $sub.drain(|m| out.push(($topic, $enc(m)))).map_err(e)?;
            };
        }
        take!(i.imu, "imu/head", rec::head);
        take!(i.cmd_user, "cmd/user", rec::command);
        take!(i.cmd_desired, "cmd/desired", rec::command);
        take!(i.cmd_safe, "cmd/safe", rec::command);
        take!(i.routes, "hmi/routes", rec::routes);
        take!(i.hmi_status, "hmi/status", rec::hmi_status);
        take!(i.bci, "hmi/bci", rec::bci_command);
        take!(i.eeg, "eeg/window", rec::eeg_window);
        take!(i.route, "nav/route", rec::route_status);
        take!(i.state, "supervisor/state", rec::supervisor_state);
        take!(i.stop, "supervisor/stop", rec::supervisor_stop);
        take!(i.clear, "supervisor/clear", rec::clear_request);
        take!(i.faults, "fault/inject", rec::fault_order);
        let mut beats: Vec<(String, Vec<u8>)> = Vec::new();
        for (n, hb) in i.heartbeats.iter_mut() {
            let topic = topics::heartbeat_service_name(n);
            hb.drain(|h| beats.push((topic.clone(), rec::heartbeat(h))))
                .map_err(e)?;
        }
        for (topic, data) in out {
            self.log_exact(topic, &data);
        }
        for (topic, data) in beats {
            self.log_exact(&topic, &data);
        }
        Ok(())
    }
}
