//! `rolland replay FILE.mcap --exact`: every recorded safety check run again through the same
//! step function on the recorded clock (`rolland_run::replay`), from the recorded inputs; the
//! checks and `cmd/safe` must come out identical. The real-time replay (without `--exact`)
//! stays the timing test.

use crate::record::ReplayArgs;
use crate::write_file;
use rolland_messages::*;
use rolland_process::{Process, Setting};
use rolland_run::recording as rec;
use rolland_run::replay::{replay_safety, ExactReplay, Recorded};
use rolland_runtime::Deployment;
use rolland_safety::SafetyState;

pub fn replay(a: &ReplayArgs) -> Result<(), String> {
    let bytes = std::fs::read(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let name = a.file.display().to_string();
    let recording = decode(&bytes).map_err(|e| format!("{name}: {e}"))?;
    let deployment = Deployment::load(&a.deployment).map_err(|e| e.to_string())?;
    let chair =
        rolland_chair::load_chair_file(&deployment.chair_path).map_err(|e| e.to_string())?;
    let (process, section) = deployment
        .processes
        .iter()
        .find(|(_, p)| p.binary == SafetyState::BINARY)
        .ok_or_else(|| format!("{}: no safety process", deployment.path.display()))?;
    // The table as the safety process makes it: its declaration's resource, same cache.
    let setting = Setting {
        name: process,
        chair: &chair,
        epoch_ns: 0,
        now_ns: 0,
        scenario: None,
        world: None,
        live: false,
        run_dir: None,
        deployment: rolland_shell::facts(&deployment, &chair),
    };
    let e = |e: rolland_process::SetupError| e.to_string();
    let params = SafetyState::params(&section.params, &setting).map_err(e)?;
    let file = SafetyState::resource_file(&params, &setting);
    let dir = file.as_ref().and(rolland_runtime::cache::default_dir());
    let name = file.unwrap_or_default();
    let (table, _) = rolland_runtime::cache::cached(dir.as_deref(), &name, |kept| {
        SafetyState::prepare(&params, &setting, kept)
    })
    .map_err(e)?;
    let r = replay_safety(&chair, &params, table, &recording);
    let json = serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?;
    write_file(&a.report, &(json + "\n"))?;
    println!("{}; report: {}", summary(&r), a.report.display());
    match r.exact() {
        true => Ok(()),
        false => Err(format!(
            "{name}: the replay differs from the recording: {}",
            r.first_difference
                .as_deref()
                .unwrap_or("nothing could be replayed")
        )),
    }
}

fn summary(r: &ExactReplay) -> String {
    format!(
        "{} of {} safety checks replayed ({} lack a recorded input): {} identical, {} verdicts agree; cmd/safe {} of {} identical; memory {} of {} carried over",
        r.replayed, r.checks, r.missing_inputs, r.checks_identical, r.verdicts_agree,
        r.commands_identical, r.commands_compared, r.memory_identical, r.memory_compared
    )
}

/// The messages of the topics the safety check reads and writes, in log order.
fn decode(bytes: &[u8]) -> Result<Vec<(u64, Recorded)>, String> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| e.to_string())?;
        let d = &m.data;
        let bad = |e: rec::DecodeError| e.to_string();
        let msg = match m.channel.topic.as_str() {
            t if t == topics::CMD_DESIRED.name => {
                Recorded::Desired(rec::decode_command(d).map_err(bad)?)
            }
            t if t == topics::CMD_SAFE.name => Recorded::Safe(rec::decode_command(d).map_err(bad)?),
            t if t == topics::ODOM.name => Recorded::Odom(rec::decode_odometry(d).map_err(bad)?),
            t if t == topics::SUPERVISOR_STOP.name => {
                Recorded::Stop(rec::decode_stop(d).map_err(bad)?)
            }
            t if t == topics::SAFETY_CHECK.name => {
                Recorded::Check(rec::decode_safety_check(d).map_err(bad)?)
            }
            t if t == topics::GRID_EVIDENCE.name => {
                let mut g = EvidenceGrid::boxed();
                rec::decode_evidence_grid(d, &mut g).map_err(bad)?;
                Recorded::Grid(g)
            }
            _ => continue,
        };
        out.push((m.log_time, msg));
    }
    // MCAP chunks may interleave; the replay walks the log in time order.
    out.sort_by_key(|(t, _)| *t);
    Ok(out)
}
