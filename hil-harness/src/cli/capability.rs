//! `hil capability`: DNV-ST-0111 Levels 1 and 2 of a vessel (the T-U barge by default), and
//! Level 3 of the T-U barge on request
//! (docs/CAPABILITY.md).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use clap::Args;

use crate::cli::args::{TransportKind, parse_seed};
use crate::cli::error::CliError;
use crate::cli::sharding::{ShardArgs, tally_line, tally_who};
use crate::dp::scenario::{Estimator, Law};
use crate::dp::vessel::Vessel;
use crate::studies::capability::environment::{GAMMA, headings};
use crate::studies::capability::level1::{self, Hull};
use crate::studies::capability::level2::Level2Loads;
use crate::studies::capability::level3::{self, Criterion, Level3Options};
use crate::studies::capability::report::{
    self, CONVENTION, CapabilityReport, Level3Report, LevelReport,
};
use crate::studies::capability::{
    Condition, ConditionResult, analyse, notation, parse_groups, vessel_groups,
};
use crate::studies::run::{ControllerKind, LinkKind, RunFailure};
use crate::studies::runner::{CampaignOptions, CampaignPreset};
use crate::studies::shard::{Execution, Shard, Tally};

/// Arguments of `hil capability`.
#[derive(Debug, Args)]
pub struct CapabilityArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The hydrodynamic database [default: the vessel's].
    #[arg(long, value_name = "DB")]
    pub db: Option<PathBuf>,
    /// The vessel file (Levels 1 and 2) [default: the T-U barge, vessels/tu-barge.toml].
    #[arg(long, value_name = "FILE")]
    pub vessel: Option<PathBuf>,
    /// Heading step (deg); must divide 360.
    #[arg(long, value_name = "DEG", default_value_t = 10.0, allow_negative_numbers = true)]
    pub heading_step: f64,
    /// Redundancy groups: `+`-joined thruster numbers, comma-separated [default: the groups of
    /// vessels/tu-barge.toml, A (1+2), B (3+4), C (5+6)].
    #[arg(long, value_name = "GROUPS")]
    pub groups: Option<String>,
    /// Factor on the Level 2 environmental loads (1: the mean loads, so that Level 3 measures
    /// what dynamics cost).
    #[arg(long, value_name = "F", default_value_t = 1.0, allow_negative_numbers = true)]
    pub level2_dynamic_factor: f64,
    /// Also rate Level 3 by time-domain runs (long: see docs/CAPABILITY.md).
    #[arg(long)]
    pub level3: bool,
    /// Level 3: the control law.
    #[arg(long, value_enum, default_value_t = Law::Obrc)]
    pub controller: Law,
    /// Level 3: what position the law sees (`passive-observer`: the wave filter of a DP
    /// system, so that the thrusters do not follow the first-order wave motion).
    #[arg(long, value_enum, default_value_t = Estimator::PassiveObserver)]
    pub estimator: Estimator,
    /// Level 3: the link to the controller (`qemu`: the firmware itself).
    #[arg(long, value_enum, default_value_t = TransportKind::Inproc)]
    pub transport: TransportKind,
    /// Level 3: the firmware ELF for `--transport qemu`.
    #[arg(long, value_name = "ELF", default_value = crate::dp::qemu::DEFAULT_FIRMWARE)]
    pub firmware: PathBuf,
    /// Level 3: statistics window of each run (s), after the 600 s initialisation.
    #[arg(long, value_name = "S", default_value_t = 10800.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Level 3: seeds per case (1, 2, …).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub seeds: u64,
    /// Level 3: first seed.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    pub seed: u64,
    /// Level 3: the headings to rate (deg, comma-separated, on the heading grid) [default: all].
    #[arg(long, value_name = "DEGS", value_delimiter = ',', allow_negative_numbers = true)]
    pub level3_headings: Option<Vec<f64>>,
    /// Level 3: largest distance from the set point of a held run (m).
    #[arg(
        long,
        value_name = "M",
        default_value_t = Criterion::default().radius_m,
        allow_negative_numbers = true
    )]
    pub radius: f64,
    /// Level 3: largest heading error of a held run (deg).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = Criterion::default().heading_deg,
        allow_negative_numbers = true
    )]
    pub heading_limit: f64,
    /// Level 3: the bisection stops when the limit is known to this many capability numbers.
    #[arg(long, value_name = "N", default_value_t = 0.25, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Level 3: parallel runs [default: the number of cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Level 3: sharding. A shard rates its share of the (condition, heading) targets into
    /// OUT/shard-M-of-N/ and writes no tables; the merge, given the shards' other options,
    /// writes them into OUT. Every Level 3 run resumes: a case already finished is read back.
    #[command(flatten)]
    pub sharding: ShardArgs,
}

fn positive(name: &str, v: f64) -> Result<(), CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CliError::usage(format!("{name} {v}: must be > 0")))
    }
}

/// `hil capability`.
pub fn cmd_capability(a: &CapabilityArgs) -> Result<(), CliError> {
    let thetas = headings(a.heading_step).map_err(CliError::usage)?;
    positive("--level2-dynamic-factor", a.level2_dynamic_factor)?;
    positive("--radius", a.radius)?;
    positive("--heading-limit", a.heading_limit)?;
    positive("--duration", a.duration)?;
    positive("--tolerance", a.tolerance)?;
    let sharded =
        a.sharding.shard.is_some() || a.sharding.shards.is_some() || !a.sharding.merge.is_empty();
    if sharded && !a.level3 {
        return Err(CliError::usage(
            "--shard, --shards and --merge shard the Level 3 runs: give --level3 (Levels 1 and \
             2 take about a second whole)",
        ));
    }
    if a.seeds == 0 {
        return Err(CliError::usage("--seeds 0: at least one seed per case"));
    }
    let l3_headings = match &a.level3_headings {
        Some(v) => {
            for h in v {
                if !thetas.iter().any(|t| (t - h).abs() < 1e-9) {
                    return Err(CliError::usage(format!(
                        "--level3-headings {h}: not on the heading grid of --heading-step {}",
                        a.heading_step
                    )));
                }
            }
            v.clone()
        }
        None => thetas.clone(),
    };
    if a.level3 && a.vessel.is_some() {
        return Err(CliError::usage(
            "--level3 with --vessel: Level 3 rates the compiled-in T-U barge only (its runs are \
             the thruster campaign's); --vessel rates Levels 1 and 2",
        ));
    }
    let vessel = match &a.vessel {
        Some(p) => Vessel::load(p).map_err(|e| CliError::usage(e.to_string()))?,
        None => Vessel::tu_barge(),
    };
    let db_path =
        a.db.clone().or_else(|| vessel.database.clone()).unwrap_or_else(crate::dp::default_db);
    let db = plant::HydroDatabase::load(&db_path).map_err(RunFailure::from)?;
    let lc = &vessel.loading_condition(&db, &vessel.loading.standby).map_err(RunFailure::from)?;
    let lcg = crate::dp::setup::lcg_from_stern_m(&db, lc).map_err(RunFailure::from)?;
    let thr: Vec<controller::allocation::Thruster<f64>> = vessel
        .controller_thrusters(lcg)
        .iter()
        .map(controller::allocation::Thruster::from_config)
        .collect();
    let groups = match &a.groups {
        Some(t) => parse_groups(t, thr.len()).map_err(CliError::usage)?,
        None => vessel_groups(&vessel),
    };
    let conditions = Condition::all(thr.len(), &groups);
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::failed(format!("{}: {e}", a.out.display())))?;

    let hull = Hull::from_vessel(&vessel, lcg);
    let thr1: Vec<_> = thr
        .iter()
        .map(|t| controller::allocation::Thruster {
            max_thrust_n: t.max_thrust_n * level1::THRUST_FACTOR,
            ..*t
        })
        .collect();
    let r1 = analyse(&thr1, &conditions, &thetas, level1::DYNAMIC_FACTOR, &|k, w| {
        level1::loads(&hull, w, thetas.get(k).copied().unwrap_or(0.0))
    });
    let t0 = Instant::now();
    let loads = Level2Loads::new(&db, &vessel, &thetas)?;
    let r2 = analyse(&thr, &conditions, &thetas, a.level2_dynamic_factor, &|k, w| loads.load(k, w));
    let l2_time = t0.elapsed().as_secs_f64();
    let level = |n: u8, f: f64, tf: f64, results: Vec<ConditionResult>| LevelReport {
        level: n,
        dynamic_factor: f,
        thrust_factor: tf,
        notation: notation(n, &results),
        results,
    };
    let lv1 = level(1, level1::DYNAMIC_FACTOR, level1::THRUST_FACTOR, r1);
    let lv2 = level(2, a.level2_dynamic_factor, 1.0, r2);
    for lv in [&lv1, &lv2] {
        let n = lv.notation.as_ref().map_or("no notation (no failure cases)", |n| &n.text);
        println!("Level {}: {n}", lv.level);
    }
    println!(
        "Level 2: {} headings x {} conditions in {l2_time:.3} s (loads and balances)",
        thetas.len(),
        conditions.len()
    );

    let level3 = if a.level3 {
        match run_level3(a, &db_path, &lv2, &l3_headings)? {
            Some(l3) => Some(l3),
            // a shard holds part of the targets: the merge writes the tables and plots
            None => return Ok(()),
        }
    } else {
        None
    };
    let rep = CapabilityReport {
        convention: CONVENTION,
        headings_deg: thetas,
        groups,
        level1_hull: hull,
        gamma: GAMMA,
        levels: vec![lv1, lv2],
        level3,
    };
    report::write_files(&a.out, &rep)?;
    let outline = report::outline(&vessel);
    for lv in &rep.levels {
        report::draw_level(&a.out, lv, &outline).map_err(RunFailure::from)?;
    }
    if let (Some(l3), Some(lv2)) = (&rep.level3, rep.levels.get(1)) {
        report::draw_l2_l3(&a.out, lv2, l3, &outline).map_err(RunFailure::from)?;
    }
    println!("capability.csv, capability.json and the plots in {}", a.out.display());
    Ok(())
}

/// The Level 3 targets (intact and the worst group at each heading, from Level 2) rated, whole
/// or merged from the shards' records; `None` when this process is one shard (its share
/// rated into OUT/shard-M-of-N/).
fn run_level3(
    a: &CapabilityArgs,
    db: &std::path::Path,
    lv2: &LevelReport,
    l3_headings: &[f64],
) -> Result<Option<Level3Report>, CliError> {
    let (link, ctrl, transport) = match a.transport {
        TransportKind::Inproc => (LinkKind::Inproc, ControllerKind::Native, "inproc"),
        TransportKind::Iceoryx2 => (LinkKind::Iceoryx2, ControllerKind::Native, "iceoryx2"),
        TransportKind::Qemu => (LinkKind::Inproc, ControllerKind::Qemu(a.firmware.clone()), "qemu"),
        TransportKind::Udp => {
            return Err(CliError::usage(
                "--transport udp runs in real time only; Level 3 runs in lockstep: use inproc, \
                 iceoryx2 or qemu",
            ));
        }
    };
    let targets = level3::targets(&lv2.results, l3_headings);
    let opts = Level3Options {
        law: a.controller,
        estimator: a.estimator,
        controller: ctrl,
        link,
        window_s: a.duration,
        seeds: (a.seed..a.seed + a.seeds).collect(),
        criterion: Criterion { radius_m: a.radius, heading_deg: a.heading_limit },
        tolerance: a.tolerance,
    };
    // A shard rates its targets whole, so within it the runner sees one resumable shard of one;
    // the unsharded run is that shard of everything, into OUT.
    let picked = a.sharding.picked()?;
    let merge = a.sharding.merge_dirs()?;
    let tally = Arc::new(Tally::default());
    let resumable = |top: PathBuf| Execution::Shard {
        shard: Shard { index: 0, count: 1 },
        top,
        tally: tally.clone(),
    };
    let (out, mine, execution) = match (picked, merge) {
        (Some((shard, _)), _) => {
            let top = a.out.join(shard.dir_name());
            (top.clone(), level3::share(a.controller, &targets, shard), resumable(top))
        }
        (None, Some(dirs)) => (
            a.out.clone(),
            targets.clone(),
            Execution::Merge { dirs, top: a.out.clone(), tally: tally.clone() },
        ),
        (None, None) => (a.out.clone(), targets.clone(), resumable(a.out.clone())),
    };
    let campaign = CampaignOptions {
        preset: CampaignPreset::Thrusters,
        jobs: a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out,
        db: db.to_path_buf(),
        actuation: crate::dp::scenario::Actuation::Thrusters,
        duration_s: None,
        seed: a.seed,
        seeds: None,
        headings_deg: None,
        base: None,
        execution,
    };
    let t0 = Instant::now();
    let limits = level3::rate(&campaign, &opts, &mine)?;
    let wall_time_s = t0.elapsed().as_secs_f64();
    let who = match (picked, a.sharding.merge.len()) {
        (None, 0) => "level 3".to_string(),
        (p, n) => tally_who(p, n),
    };
    println!("{}", tally_line(&who, &tally, wall_time_s));
    for l in &limits {
        println!(
            "Level 3 {} {:>5.1}°: number {:.2} (wind {:.1} m/s; seeds {:.2}–{:.2}), Level 2 {:.2}, ratio {:.3}",
            l.target.condition,
            l.target.heading_deg,
            l.number_fraction,
            l.limiting_wind_ms,
            l.per_seed_spread.0,
            l.per_seed_spread.1,
            l.target.level2_number,
            l.ratio_to_level2
        );
    }
    if let Some((shard, _)) = picked {
        println!(
            "shard {shard}: {} of {} targets rated, records in {}; merge the shards with \
             --merge",
            mine.len(),
            targets.len(),
            campaign.out.display()
        );
        return Ok(None);
    }
    let runs = limits.iter().map(|l| l.cases.len()).sum();
    let notation = level3::notation(&limits);
    let all_round = l3_headings.len() == lv2.results.first().map_or(0, |c| c.limits.len());
    match &notation {
        Some(n) if all_round => println!("Level 3: {}", n.text),
        Some(n) => {
            println!("Level 3: {} over the {} headings rated only", n.text, l3_headings.len())
        }
        None => println!("Level 3: no notation (no heading within ±30° of the bow rated)"),
    }
    Ok(Some(Level3Report {
        law: a.controller.name(),
        estimator: a.estimator,
        transport,
        window_s: a.duration,
        seeds: opts.seeds.clone(),
        criterion: opts.criterion,
        tolerance: a.tolerance,
        notation,
        all_round,
        limits,
        runs,
        wall_time_s,
    }))
}
