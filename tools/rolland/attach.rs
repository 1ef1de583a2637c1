//! Joining a running deployment from the command line (`rolland fault`, `latency`, `record`,
//! `clear`): below every command module, so none of them needs another to reach a run.

use rolland_runtime::ipc::RunIdentity;
use rolland_runtime::Ipc;

/// A node of this tool (`tool` + pid) in the running deployment `run_id`.
pub fn attach(run_id: &str, tool: &str) -> Result<Ipc, String> {
    let run = RunIdentity::named(run_id);
    if !run.root.exists() {
        return Err(format!("no run `{run_id}` on this machine"));
    }
    Ipc::open(&run, &format!("{tool}{}", std::process::id())).map_err(|e| e.to_string())
}
