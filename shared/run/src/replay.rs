//! The deterministic replay of the safety check: every recorded check is run again through
//! the same step function, on the recorded clock, from the memory it was recorded with and
//! the very inputs it names (`SafetyCheck::input_seqs`); the check and the `cmd/safe` it
//! produces must be the recorded ones bit for bit, and the memory it leaves must be the one
//! the next recorded check started from. Pure: the tool decodes the recording.

use rolland_chair::ChairConfig;
use rolland_messages::*;
use rolland_safety::{SafetyInputs, SafetyParams, SafetyState};
use rolland_safety_layer::VirtualSensorTable;
use std::collections::BTreeMap;
use std::sync::Arc;

/// One recorded message of the topics the safety check reads or writes.
pub enum Recorded {
    Desired(VelocityCommand),
    Odom(Odometry),
    Grid(Box<EvidenceGrid>),
    Stop(SupervisorStop),
    Check(SafetyCheck),
    Safe(VelocityCommand),
}

/// How far a replay reproduced the recorded checks.
#[derive(Debug, Default, Clone, PartialEq, serde::Serialize)]
pub struct ExactReplay {
    /// Recorded checks.
    pub checks: u64,
    /// Checks whose inputs were all in the recording, so they could be run again.
    pub replayed: u64,
    /// Checks with an input the recording lacks (a recorder that fell behind).
    pub missing_inputs: u64,
    /// Replayed checks identical to the recorded ones (every field, bit for bit).
    pub checks_identical: u64,
    /// … with the same verdict.
    pub verdicts_agree: u64,
    /// Replayed checks whose `cmd/safe` was recorded, and those identical to it.
    pub commands_compared: u64,
    pub commands_identical: u64,
    /// Consecutive recorded checks, and those where the memory left by one is the memory the
    /// next started from.
    pub memory_compared: u64,
    pub memory_identical: u64,
    /// The first difference found, for the reader.
    pub first_difference: Option<String>,
}

impl ExactReplay {
    /// Whether everything that could be compared was identical, and anything was.
    pub fn exact(&self) -> bool {
        self.replayed > 0
            && self.checks_identical == self.replayed
            && self.commands_identical == self.commands_compared
            && self.memory_identical == self.memory_compared
    }
}

/// How long after a check its inputs may still be logged (the recorder takes topics in turn).
const LOG_SLACK_NS: u64 = 500_000_000;

/// Messages by `header.seq`, as of some log time (a restarted publisher reuses numbers: the
/// newest one logged wins).
#[derive(Default)]
struct BySeq<'a> {
    desired: BTreeMap<u64, &'a VelocityCommand>,
    odom: BTreeMap<u64, &'a Odometry>,
    grid: BTreeMap<u64, &'a EvidenceGrid>,
    stop: BTreeMap<u64, &'a SupervisorStop>,
    safe: BTreeMap<u64, &'a VelocityCommand>,
}

impl<'a> BySeq<'a> {
    fn add(&mut self, m: &'a Recorded) {
        match m {
            Recorded::Desired(d) => drop(self.desired.insert(d.header.seq, d)),
            Recorded::Odom(o) => drop(self.odom.insert(o.header.seq, o)),
            Recorded::Grid(g) => drop(self.grid.insert(g.header.seq, g)),
            Recorded::Stop(s) => drop(self.stop.insert(s.header.seq, s)),
            Recorded::Safe(c) => drop(self.safe.insert(c.header.seq, c)),
            Recorded::Check(_) => {}
        }
    }

    /// The inputs a check names; `None` if one it names was not recorded.
    fn inputs(&self, seqs: &[u64; 4]) -> Option<SafetyInputs<'a>> {
        fn find<'a, T>(map: &BTreeMap<u64, &'a T>, seq: u64) -> Option<Option<&'a T>> {
            match seq {
                0 => Some(None),
                s => map.get(&s).map(|m| Some(*m)),
            }
        }
        Some(SafetyInputs {
            desired: find(&self.desired, seqs[INPUT_DESIRED])?,
            odom: find(&self.odom, seqs[INPUT_ODOM])?,
            grid: find(&self.grid, seqs[INPUT_GRID])?,
            stop: find(&self.stop, seqs[INPUT_STOP])?,
        })
    }
}

/// Replays every check of `recording` (`(log_ns, message)`, in log order) with the safety
/// parameters and table of the recorded run.
pub fn replay_safety(
    chair: &ChairConfig,
    params: &SafetyParams,
    table: Option<Arc<VirtualSensorTable>>,
    recording: &[(u64, Recorded)],
) -> ExactReplay {
    let mut state = SafetyState::with_table(chair, params, table);
    let mut seen = BySeq::default();
    let mut ahead = 0;
    let mut out = ExactReplay::default();
    // The memory the previous check left, and the seq of the check that should start from it.
    let mut left: Option<(u64, SafetyMemory)> = None;
    for (log_ns, m) in recording {
        let Recorded::Check(check) = m else { continue };
        while let Some((t, next)) = recording
            .get(ahead)
            .filter(|(t, _)| *t <= log_ns + LOG_SLACK_NS)
        {
            let _ = t;
            seen.add(next);
            ahead += 1;
        }
        out.checks += 1;
        if let Some((seq, memory)) = left.take() {
            if seq == check.header.seq {
                out.memory_compared += 1;
                match same_memory(&memory, &check.memory) {
                    true => out.memory_identical += 1,
                    false => note(&mut out, check, "memory", &memory, &check.memory),
                }
            }
        }
        let Some(inputs) = seen.inputs(&check.input_seqs) else {
            out.missing_inputs += 1;
            continue;
        };
        out.replayed += 1;
        state.restore(&check.memory);
        let (mut cmd, mut again) = state.step(check.header.stamp_ns, &inputs);
        (cmd.header.seq, again.header.seq) = (check.header.seq, check.header.seq);
        left = Some((check.header.seq + 1, state.memory()));
        out.verdicts_agree += u64::from(again.verdict == check.verdict);
        match same_check(&again, check) {
            true => out.checks_identical += 1,
            false => note(&mut out, check, "check", &again, check),
        }
        if let Some(recorded) = seen.safe.get(&check.header.seq) {
            out.commands_compared += 1;
            match same_command(&cmd, recorded) {
                true => out.commands_identical += 1,
                false => note(&mut out, check, "cmd/safe", &cmd, *recorded),
            }
        }
    }
    out
}

fn note(
    out: &mut ExactReplay,
    at: &SafetyCheck,
    what: &str,
    got: &dyn std::fmt::Debug,
    want: &dyn std::fmt::Debug,
) {
    if out.first_difference.is_none() {
        let seq = at.header.seq;
        out.first_difference = Some(format!(
            "check {seq}: {what}: replayed {got:?}, recorded {want:?}"
        ));
    }
}

/// Equal bit for bit (∞ and NaN included).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn same_header(a: &Header, b: &Header) -> bool {
    (a.seq, a.stamp_ns, a.origin_ns) == (b.seq, b.stamp_ns, b.origin_ns)
}

fn same_check(a: &SafetyCheck, b: &SafetyCheck) -> bool {
    let floats = [
        (a.requested_v, b.requested_v),
        (a.requested_omega, b.requested_omega),
        (a.permitted_v, b.permitted_v),
        (a.permitted_omega, b.permitted_omega),
        (a.nearest_hit_m, b.nearest_hit_m),
        (a.stop_time_s, b.stop_time_s),
        (a.stop_distance_m, b.stop_distance_m),
    ];
    same_header(&a.header, &b.header)
        && floats.iter().all(|&(x, y)| same(x, y))
        && (a.limited_by, a.verdict, a.cells_hit, a.stale_inputs)
            == (b.limited_by, b.verdict, b.cells_hit, b.stale_inputs)
        && a.input_seqs == b.input_seqs
        && same_memory(&a.memory, &b.memory)
}

fn same_command(a: &VelocityCommand, b: &VelocityCommand) -> bool {
    same_header(&a.header, &b.header)
        && same(a.v, b.v)
        && same(a.omega, b.omega)
        && a.limited_by == b.limited_by
}

fn same_memory(a: &SafetyMemory, b: &SafetyMemory) -> bool {
    let (p, q) = (&a.last_odom_pose, &b.last_odom_pose);
    let floats = [
        (a.v, b.v),
        (a.omega, b.omega),
        (a.hold_scale, b.hold_scale),
        (p.x, q.x),
        (p.y, q.y),
        (p.theta, q.theta),
    ];
    floats.iter().all(|&(x, y)| same(x, y))
        && (a.clear_streak, a.last_ns, a.seen) == (b.clear_streak, b.last_ns, b.seen)
        && (
            a.last_odom_seq,
            a.last_odom_stamp_ns,
            a.odom_suspect_until_ns,
        ) == (
            b.last_odom_seq,
            b.last_odom_stamp_ns,
            b.odom_suspect_until_ns,
        )
}
