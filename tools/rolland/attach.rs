//! Joining a running deployment from the command line (`rolland fault`, `latency`, `record`,
//! `clear`): below every command module, so none of them needs another to reach a run.

use rolland_runtime::ipc::RunIdentity;
use rolland_runtime::Ipc;
use std::path::PathBuf;

/// The file in a run's root naming its deployment and scenario, for tools that join it.
const RUN_FILES: &str = "run.toml";

#[derive(serde::Serialize, serde::Deserialize)]
pub struct RunFiles {
    pub deployment: PathBuf,
    pub scenario: PathBuf,
}

/// Written when a set starts (its root goes with it when the run is cleaned up).
pub fn write_run_files(run: &RunIdentity, deployment: &str, scenario: &str) -> Result<(), String> {
    let files = RunFiles {
        deployment: deployment.into(),
        scenario: scenario.into(),
    };
    let text = toml::to_string(&files).map_err(|e| e.to_string())?;
    let path = run.root.join(RUN_FILES);
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The deployment and scenario the running set `run_id` was started with.
pub fn run_files(run_id: &str) -> Result<RunFiles, String> {
    let path = RunIdentity::named(run_id).root.join(RUN_FILES);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "run `{run_id}`: {}: {e} (not started by `rolland run` on this machine?)",
            path.display()
        )
    })?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// A node of this tool (`tool` + pid) in the running deployment `run_id`.
pub fn attach(run_id: &str, tool: &str) -> Result<Ipc, String> {
    let run = RunIdentity::named(run_id);
    if !run.root.exists() {
        return Err(format!("no run `{run_id}` on this machine"));
    }
    Ipc::open(&run, &format!("{tool}{}", std::process::id())).map_err(|e| e.to_string())
}
