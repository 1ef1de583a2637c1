//! One subscriber on every topic and heartbeat of a run, for the tools that watch a whole set
//! (`rolland latency`, `rolland record`).

use rolland_messages::*;
use rolland_runtime::{Ipc, IpcError, Latest};

pub struct Taps {
    pub lasers: [Latest<LaserScan>; 2],
    pub odom: Latest<Odometry>,
    pub imu: Latest<HeadOrientation>,
    pub evidence: Latest<EvidenceGrid>,
    pub distance: Latest<DistanceGrid>,
    pub graph: Latest<VoronoiGraph>,
    pub cmd_user: Latest<VelocityCommand>,
    pub cmd_desired: Latest<VelocityCommand>,
    pub cmd_safe: Latest<VelocityCommand>,
    pub goal: Latest<NavGoal>,
    pub trajectory: Latest<Trajectory>,
    pub routes: Latest<RouteSet>,
    pub check: Latest<SafetyCheck>,
    pub truth: Latest<SimTruth>,
    pub state: Latest<SupervisorState>,
    pub stop: Latest<SupervisorStop>,
    pub clear: Latest<ClearRequest>,
    pub faults: Latest<FaultOrder>,
    pub correction: Latest<MapCorrection>,
    pub hmi_status: Latest<HmiStatus>,
    pub route: Latest<RouteStatus>,
    pub doors: Latest<DoorList>,
    pub bci: Latest<BciCommand>,
    pub eeg: Latest<EegWindow>,
    /// `(process, its heartbeat)`.
    pub heartbeats: Vec<(String, Latest<Heartbeat>)>,
}

impl Taps {
    pub fn open(ipc: &Ipc, processes: &[String]) -> Result<Self, IpcError> {
        Ok(Self {
            lasers: [
                ipc.subscriber(topics::LASER_FRONT)?,
                ipc.subscriber(topics::LASER_REAR)?,
            ],
            odom: ipc.subscriber(topics::ODOM)?,
            imu: ipc.subscriber(topics::IMU_HEAD)?,
            evidence: ipc.subscriber(topics::GRID_EVIDENCE)?,
            distance: ipc.subscriber(topics::GRID_DISTANCE)?,
            graph: ipc.subscriber(topics::GRAPH_VORONOI)?,
            cmd_user: ipc.subscriber(topics::CMD_USER)?,
            cmd_desired: ipc.subscriber(topics::CMD_DESIRED)?,
            cmd_safe: ipc.subscriber(topics::CMD_SAFE)?,
            goal: ipc.subscriber(topics::NAV_GOAL)?,
            trajectory: ipc.subscriber(topics::NAV_TRAJECTORY)?,
            routes: ipc.subscriber(topics::HMI_ROUTES)?,
            check: ipc.subscriber(topics::SAFETY_CHECK)?,
            truth: ipc.subscriber(topics::SIM_TRUTH)?,
            state: ipc.subscriber(topics::SUPERVISOR_STATE)?,
            stop: ipc.subscriber(topics::SUPERVISOR_STOP)?,
            clear: ipc.subscriber(topics::SUPERVISOR_CLEAR)?,
            faults: ipc.subscriber(topics::FAULT_INJECT)?,
            correction: ipc.subscriber(topics::MAP_CORRECTION)?,
            hmi_status: ipc.subscriber(topics::HMI_STATUS)?,
            route: ipc.subscriber(topics::NAV_ROUTE)?,
            doors: ipc.subscriber(topics::MAP_DOORS)?,
            bci: ipc.subscriber(topics::HMI_BCI)?,
            eeg: ipc.subscriber(topics::EEG_WINDOW)?,
            heartbeats: processes
                .iter()
                .map(|n| {
                    ipc.subscriber_named::<Heartbeat>(&topics::heartbeat_service_name(n))
                        .map(|s| (n.clone(), s))
                })
                .collect::<Result<_, _>>()?,
        })
    }
}
