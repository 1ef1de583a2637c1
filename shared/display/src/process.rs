//! `display` as a process: reads what the screen shows, builds a frame each cycle, hands it
//! to the web server. Only a live set's display listens on its port (the lockstep runner and
//! the tools build frames and serve nothing); a port already taken is reported once and the
//! process runs on without a page, as a display that cannot be seen must not stop the chair.

use crate::screen::{ScreenBuilder, ScreenInputs};
use crate::server::DisplayServer;
use rolland_messages::*;
use rolland_process::{Setting, SetupError, StepError};

/// `[processes.display.params]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisplayParams {
    /// The address to listen on (`0.0.0.0` to be seen from a tablet on the chair's network).
    pub bind: String,
    /// The page's port (0: any free one, printed at start).
    pub port: u16,
    /// The local map's side, m, and its squares, m.
    pub window_m: f64,
    pub cell_m: f64,
}

impl Default for DisplayParams {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1".into(),
            port: 8080,
            window_m: 8.0,
            cell_m: 0.1,
        }
    }
}

impl DisplayParams {
    fn validate(&self, section: &str) -> Result<(), String> {
        if self.bind.trim().is_empty() {
            return Err(format!("{section}.bind: must name an address"));
        }
        if !(2.0..=20.0).contains(&self.window_m) {
            return Err(format!(
                "{section}.window_m = {}: must be in 2..=20",
                self.window_m
            ));
        }
        if !(0.05..=0.5).contains(&self.cell_m) {
            return Err(format!(
                "{section}.cell_m = {}: must be in 0.05..=0.5",
                self.cell_m
            ));
        }
        Ok(())
    }
}

pub struct DisplayState {
    builder: ScreenBuilder,
    server: Option<DisplayServer>,
}

impl DisplayState {
    /// The address the page is served on, if it is.
    pub fn address(&self) -> Option<&str> {
        self.server.as_ref().map(|s| s.address.as_str())
    }
}

impl rolland_process::Process for DisplayState {
    const BINARY: &'static str = "rolland-display";
    type Params = DisplayParams;
    type Resource = ();
    type Ports<B: Bus> = DisplayPorts<B>;

    fn check(params: &DisplayParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params.validate(&section).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<DisplayPorts<B>, PortError> {
        Ok(DisplayPorts {
            odom: bus.reader(topics::ODOM)?,
            grid: bus.reader(topics::GRID_DISTANCE)?,
            routes: bus.reader(topics::HMI_ROUTES)?,
            status: bus.reader(topics::HMI_STATUS)?,
            check: bus.reader(topics::SAFETY_CHECK)?,
            stop: bus.reader(topics::SUPERVISOR_STOP)?,
            route: bus.reader(topics::NAV_ROUTE)?,
        })
    }
    fn set_up(params: &DisplayParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let server = match setting.live {
            false => None,
            true => match DisplayServer::start(&params.bind, params.port) {
                Ok(s) => {
                    eprintln!("display: the chair's screen is at http://{}/", s.address);
                    Some(s)
                }
                Err(e) => {
                    eprintln!("display: {e}; running on without a page");
                    None
                }
            },
        };
        Ok(DisplayState {
            builder: ScreenBuilder::new(params.window_m, params.cell_m, setting.epoch_ns),
            server,
        })
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut DisplayPorts<B>) -> Result<(), StepError> {
        p.odom.refresh()?;
        p.grid.refresh()?;
        p.routes.refresh()?;
        p.status.refresh()?;
        p.check.refresh()?;
        p.stop.refresh()?;
        p.route.refresh()?;
        let inputs = ScreenInputs {
            odom: p.odom.latest(),
            grid: p.grid.latest(),
            routes: p.routes.latest(),
            status: p.status.latest(),
            check: p.check.latest(),
            stop: p.stop.latest(),
            route: p.route.latest(),
        };
        let screen = self.builder.step(now_ns, &inputs);
        if let Some(s) = &self.server {
            let json = serde_json::to_string(&screen)
                .map_err(|e| StepError::Refused(format!("display frame: {e}")))?;
            s.publish(json);
        }
        Ok(())
    }
}

/// The ports of [`DisplayState`] as a process.
pub struct DisplayPorts<B: Bus> {
    odom: B::Reader<Odometry>,
    grid: B::Reader<DistanceGrid>,
    routes: B::Reader<RouteSet>,
    status: B::Reader<HmiStatus>,
    check: B::Reader<SafetyCheck>,
    stop: B::Reader<SupervisorStop>,
    route: B::Reader<RouteStatus>,
}
