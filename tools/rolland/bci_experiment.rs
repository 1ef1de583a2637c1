//! `rolland experiment bci`: the SSVEP BCI (thesis A.8 §1.3, the pilot of §3.3). First the BCI
//! alone, as a BCI study measures it, over a range of SNRs (`rolland_bci::evaluation`: looks
//! at randomly drawn lights, then looking at nothing): accuracy, missed looks, false commands
//! per minute and the information transfer rate, tabled and plotted. Then drives through the
//! built-in building's hallways by the four directional commands at one SNR
//! (`scenarios/building_bci.toml`): commands sent, their accuracy against the light looked
//! at, time and mean speed to the course's end, collisions — beside the thesis's pilot.

use crate::doors::Output;
use crate::{prepare, write_file, RunArgs};
use rolland_bci::{evaluate, BciParams, Figures, Session};
use rolland_run::lockstep;
use rolland_run::report::BciReport;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct BciArgs {
    /// The drives' SNR (SSVEP over the EEG's background), dB.
    #[arg(long, default_value_t = -14.0, allow_hyphen_values = true)]
    pub snr: f64,
    /// The sweep's SNRs, dB.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "-28,-26,-24,-22,-20,-18,-16,-14,-12,-10"
    )]
    pub snrs: Vec<f64>,
    /// Looks per SNR in the sweep (the pilot: about 40 commands).
    #[arg(long, default_value_t = 40)]
    pub looks: u32,
    /// Drives through the hallways (each a different user's EEG).
    #[arg(long, default_value_t = 3)]
    pub drives: u64,
    /// The chair's top speed when driven by the BCI, m/s (a command takes about 2 s).
    #[arg(long, default_value_t = 0.8)]
    pub v_max: f64,
    /// A short form (CI): 10 looks per SNR, five SNRs, one drive.
    #[arg(long)]
    pub quick: bool,
    /// Report (JSON); the text table and the plot (SVG) are written beside it.
    #[arg(long, default_value = "target/bci-experiment.json")]
    pub report: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/building_bci.toml"))]
    pub scenario: PathBuf,
}

/// The course's end is reached within this, m.
const ARRIVED_M: f64 = 1.5;

#[derive(Serialize)]
struct Drive {
    seed: u64,
    arrived: bool,
    time_s: f64,
    distance_m: f64,
    mean_speed_mps: f64,
    collisions: u32,
    bci: BciReport,
}

pub fn bci(args: &BciArgs) -> Result<(), String> {
    let out = Output::new(&args.report, "bci-experiment")?;
    let (snrs, looks, drives) = match args.quick {
        true => (vec![-26.0, -22.0, -18.0, -14.0, -10.0], 10, 1),
        false => (args.snrs.clone(), args.looks, args.drives),
    };
    let session = Session {
        looks,
        idle_s: if args.quick { 30.0 } else { 120.0 },
        ..Default::default()
    };
    let bci = bci_params(&args.deployment)?;
    let sweep: Vec<Figures> = snrs
        .iter()
        .map(|&snr| evaluate(snr, &session, &bci, 1))
        .collect();
    let mut runs = Vec::new();
    for seed in 1..=drives {
        eprint!("[{seed}/{drives}] a drive at {} dB … ", args.snr);
        let d = drive(args, &out, seed)?;
        eprintln!(
            "{} in {:.0} s, {} commands",
            if d.arrived {
                "arrived"
            } else {
                "did NOT arrive"
            },
            d.time_s,
            d.bci.commands
        );
        runs.push(d);
    }
    let text = text(&sweep, &runs, args.snr, args.v_max);
    print!("{text}");
    let stem = out.stem.clone();
    let parent = args.report.parent().map(PathBuf::from).unwrap_or_default();
    write_file(&parent.join(format!("{stem}.txt")), &text)?;
    write_file(&parent.join(format!("{stem}.svg")), &plot(&sweep))?;
    let json = serde_json::json!({
        "session": { "looks": looks, "look_s": session.look_s, "rest_s": session.rest_s,
                     "idle_s": session.idle_s },
        "sweep": sweep, "drive_snr_db": args.snr, "v_max": args.v_max, "drives": runs,
    });
    write_file(&args.report, &format!("{json:#}\n"))
}

/// The `bci` process's parameters in the deployment (its defaults where it has none).
fn bci_params(deployment: &std::path::Path) -> Result<BciParams, String> {
    let mut table = crate::experiment::deployment_table(deployment)?;
    let Some(p) = crate::experiment::params_of(&mut table, "bci") else {
        return Ok(BciParams::default());
    };
    let p: BciParams = toml::Value::Table(p.clone())
        .try_into()
        .map_err(|e: toml::de::Error| format!("processes.bci.params: {}", e.message()))?;
    p.validate("processes.bci.params")?;
    Ok(p)
}

fn drive(args: &BciArgs, out: &Output, seed: u64) -> Result<Drive, String> {
    let mut table = crate::experiment::deployment_table(&args.deployment)?;
    if let Some(p) = crate::experiment::params_of(&mut table, "planning") {
        p.insert("v_max".into(), args.v_max.into());
    }
    let deployment = out.dir.join(format!("{}.deployment.toml", out.stem));
    write_file(
        &deployment,
        &toml::to_string(&table).map_err(|e| e.to_string())?,
    )?;
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| format!("{}: {e}", args.scenario.display()))?;
    let mut scenario: toml::Table = toml::from_str(&text)
        .map_err(|e| format!("{}: {}", args.scenario.display(), e.message()))?;
    if let Some(user) = scenario.get_mut("user").and_then(|u| u.as_table_mut()) {
        user.insert("snr_db".into(), args.snr.into());
        user.insert("seed".into(), (seed as i64).into());
    }
    let path = out.dir.join(format!("{}-{seed}.scenario.toml", out.stem));
    write_file(
        &path,
        &toml::to_string(&scenario).map_err(|e| e.to_string())?,
    )?;
    let report = out.dir.join(format!("{}-{seed}.json", out.stem));
    let prepared = prepare(&RunArgs::lockstep_run(deployment, path, report))?;
    let end = prepared
        .scenario
        .person
        .as_ref()
        .and_then(|p| p.course.last().copied())
        .ok_or("the scenario has no BCI user with a course")?;
    let (report, trace) = lockstep::run_lockstep(
        &prepared.deployment,
        &prepared.chair,
        &prepared.scenario,
        &prepared.world,
    )?;
    let (arrived, span) = crate::head_experiment::span_to(&trace.trail, end, ARRIVED_M);
    let distance_m = crate::head_experiment::span_length(span);
    let time_s = crate::head_experiment::span_time(span);
    Ok(Drive {
        seed,
        arrived,
        time_s,
        distance_m,
        mean_speed_mps: distance_m / time_s.max(1e-9),
        collisions: report.collisions,
        bci: report.bci,
    })
}

fn text(sweep: &[Figures], drives: &[Drive], snr: f64, v_max: f64) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "The BCI alone ({} looks per SNR, then looking at nothing):",
        sweep.first().map_or(0, |f| f.looks)
    );
    let _ = writeln!(
        t,
        "  SNR dB   accuracy  missed  false/min  to command s  ITR bits/min"
    );
    for f in sweep {
        let to_command = match f.correct {
            0 => "-".to_string(),
            _ => format!("{:.2}", f.time_to_command_s),
        };
        let _ = writeln!(
            t,
            "  {:>6.1}   {:>7.1} %  {:>6}  {:>9.2}  {:>12}  {:>12.1}",
            f.snr_db,
            100.0 * f.accuracy,
            f.missed,
            f.false_per_min,
            to_command,
            f.itr_bits_per_min
        );
    }
    let _ = writeln!(
        t,
        "  thesis (Bremen BCI, 11 subjects): 97.5 % on average, 27–30 bits/min (11–43)"
    );
    let _ = writeln!(
        t,
        "\nDrives through the building's hallways at {snr} dB, v_max {v_max} m/s:"
    );
    let _ = writeln!(
        t,
        "  drive  arrived  time s  length m  speed m/s  commands  accuracy  collisions"
    );
    for d in drives {
        let _ = writeln!(
            t,
            "  {:>5}  {:>7}  {:>6.0}  {:>8.1}  {:>9.2}  {:>8}  {:>8}  {:>10}",
            d.seed,
            if d.arrived { "yes" } else { "NO" },
            d.time_s,
            d.distance_m,
            d.mean_speed_mps,
            d.bci.commands,
            d.bci
                .accuracy
                .map_or("-".into(), |a| format!("{:.1} %", 100.0 * a)),
            d.collisions
        );
    }
    let _ = writeln!(
        t,
        "  thesis pilot (one subject, office hallways): ≈ 40 commands, > 95 %, 0.56 m/s"
    );
    t
}

/// Accuracy (%), ITR (bits/min) and false commands (per minute × 10) against SNR.
fn plot(sweep: &[Figures]) -> String {
    let (w, h, m) = (640.0, 400.0, 50.0);
    let (lo, hi) = sweep.iter().fold((f64::MAX, f64::MIN), |(a, b), f| {
        (a.min(f.snr_db), b.max(f.snr_db))
    });
    let span = (hi - lo).max(1.0);
    let x = |snr: f64| m + (snr - lo) / span * (w - 2.0 * m);
    let y = |v: f64| h - m - v.clamp(0.0, 100.0) / 100.0 * (h - 2.0 * m);
    let line = |f: &dyn Fn(&Figures) -> f64, colour: &str| {
        let pts: Vec<String> = sweep
            .iter()
            .map(|s| format!("{:.1},{:.1}", x(s.snr_db), y(f(s))))
            .collect();
        format!(
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"3\" points=\"{}\"/>\n",
            pts.join(" ")
        )
    };
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"14\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    let _ = writeln!(s, "<text x=\"{m}\" y=\"24\" font-size=\"16\">SSVEP BCI: accuracy, ITR and false commands against SNR</text>");
    for v in [0.0, 25.0, 50.0, 75.0, 100.0] {
        let _ = writeln!(s, "<line x1=\"{m}\" x2=\"{}\" y1=\"{2:.1}\" y2=\"{2:.1}\" stroke=\"#ddd\"/><text x=\"8\" y=\"{:.1}\">{v}</text>", w - m, y(v), y(v) + 5.0);
    }
    for f in sweep {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            x(f.snr_db),
            h - m + 20.0,
            f.snr_db
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">SNR, dB</text>",
        w / 2.0,
        h - 8.0
    );
    s += &line(&|f| 100.0 * f.accuracy, "#1b5e20");
    s += &line(&|f| f.itr_bits_per_min, "#0d47a1");
    s += &line(&|f| 10.0 * f.false_per_min, "#b71c1c");
    let legend = [
        ("#1b5e20", "accuracy, %"),
        ("#0d47a1", "ITR, bits/min"),
        ("#b71c1c", "false commands per 10 min"),
    ];
    for (i, (c, l)) in legend.iter().enumerate() {
        let yy = 48.0 + 18.0 * i as f64;
        let _ = writeln!(s, "<rect x=\"{}\" y=\"{}\" width=\"14\" height=\"4\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{l}</text>", w - 260.0, yy - 4.0, w - 240.0, yy);
    }
    s + "</svg>\n"
}
