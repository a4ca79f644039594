//! `hil bench --lockstep`: the default scenario in one process (`hil run`) against two
//! (`hil plant` and `hil controller` over iceoryx2), alone and two runs at once, alternated in
//! one command; and the CPU time each side of a two-process run spends per simulated second,
//! in lockstep and in real time. With a baseline binary, every case runs with it too, in the
//! same rounds, so that a change is measured against the code before it under the same load.
//!
//! Every run is a child process of this one. A run's rate is its own `realtime_factor`
//! (`summary.json`: simulated time over the wall time of its loop, start-up excluded); a
//! process's CPU time is what `getrusage(RUSAGE_CHILDREN)` gains when it is reaped (the
//! children are reaped one at a time, and none starts children of its own). The CPU time of a
//! real-time loop is that of a long run less that of a short one over the simulated time they
//! differ by, which takes the processes' start-up (loading the database, building the plant)
//! out.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use nix::sys::resource::{UsageWho, getrusage};

use crate::link::ipc::unique_link_name;
use crate::studies::bench::BenchError;

/// What to measure.
#[derive(Debug, Clone)]
pub struct LockstepBenchOptions {
    /// The binary under test (this one).
    pub exe: PathBuf,
    /// The binary to compare it with, if any (another build of `hil`).
    pub baseline: Option<PathBuf>,
    /// Rounds; each round runs every case once, in the same order.
    pub rounds: usize,
    /// Simulated duration of the lockstep runs (s; `None`: the default scenario's).
    pub duration_s: Option<f64>,
    /// Speed-up of the real-time runs (0: no real-time case).
    pub realtime_speedup: f64,
    /// Simulated duration of the real-time runs (s).
    pub realtime_duration_s: f64,
}

/// One run of one process (a one-process run, or one side of a two-process run).
#[derive(Debug, Clone, Copy)]
struct Proc {
    /// CPU time (user + system).
    cpu: Duration,
}

/// One run: its rate and the CPU time of its processes.
#[derive(Debug, Clone, Copy)]
struct RunResult {
    /// Simulated time over loop wall time.
    rate: f64,
    /// Simulated time (s).
    simulated_s: f64,
    /// Controller periods run.
    steps: f64,
    /// The plant's process (the only one of a one-process run).
    plant: Proc,
    /// The controller's process (two-process runs).
    controller: Option<Proc>,
}

fn cpu_of_children() -> Result<Duration, BenchError> {
    let u = getrusage(UsageWho::RUSAGE_CHILDREN).map_err(|e| format!("getrusage: {e}"))?;
    let d = |t: nix::sys::time::TimeVal| {
        Duration::from_secs(t.tv_sec().max(0) as u64)
            + Duration::from_micros(t.tv_usec().max(0) as u64)
    };
    Ok(d(u.user_time()) + d(u.system_time()))
}

/// A child running `exe args`, its output into `log`.
fn start(exe: &Path, args: &[String], log: &Path) -> Result<Child, BenchError> {
    let file = std::fs::File::create(log).map_err(|e| format!("{}: {e}", log.display()))?;
    let err = file.try_clone().map_err(|e| format!("{}: {e}", log.display()))?;
    Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err)
        .spawn()
        .map_err(|e| format!("spawning {}: {e}", exe.display()))
}

/// Reaps `child` and returns its CPU time; a failed run is an error quoting its output.
fn reap(mut child: Child, log: &Path) -> Result<Proc, BenchError> {
    let before = cpu_of_children()?;
    let status = child.wait().map_err(|e| format!("waiting for a run: {e}"))?;
    let cpu = cpu_of_children()?.saturating_sub(before);
    if !status.success() {
        let out = std::fs::read_to_string(log).unwrap_or_default();
        return Err(format!("a benchmark run failed ({status}):\n{out}"));
    }
    Ok(Proc { cpu })
}

fn rate_of(out: &Path) -> Result<(f64, f64, f64), BenchError> {
    let file = out.join("summary.json");
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let get = |k: &str| {
        v.get(k)
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| format!("{}: no {k}", file.display()))
    };
    Ok((get("realtime_factor")?, get("duration_s")?, get("steps")?))
}

/// How a run is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    /// `hil run`: plant and controller in one process.
    One,
    /// `hil plant` and `hil controller` over iceoryx2.
    Two,
}

/// Where a run writes: a fresh folder under `dir`.
struct Slot {
    out: PathBuf,
    logs: [PathBuf; 2],
}

fn slot(dir: &Path, n: &mut usize) -> Slot {
    *n += 1;
    let base = dir.join(format!("run{n}"));
    Slot {
        out: base.join("out"),
        logs: [base.with_extension("plant.log"), base.with_extension("ctrl.log")],
    }
}

/// Runs `copies` runs of `shape` at once with `exe` (and `extra` flags on every side).
fn at_once(
    exe: &Path,
    shape: Shape,
    copies: usize,
    extra: &[String],
    dir: &Path,
    n: &mut usize,
) -> Result<Vec<RunResult>, BenchError> {
    let mut started = Vec::new();
    for _ in 0..copies {
        let s = slot(dir, n);
        let out = s.out.to_string_lossy().into_owned();
        let flags = |v: &[&str]| -> Vec<String> {
            v.iter().map(|a| a.to_string()).chain(extra.iter().cloned()).collect()
        };
        match shape {
            Shape::One => {
                let p = start(exe, &flags(&["run", "--no-plots", "--out", &out]), &s.logs[0])?;
                started.push((s, p, None));
            }
            Shape::Two => {
                let link = unique_link_name("bench-ls");
                let p = start(
                    exe,
                    &flags(&["plant", "--quiet", "--link", &link, "--no-plots", "--out", &out]),
                    &s.logs[0],
                )?;
                let c =
                    start(exe, &flags(&["controller", "--quiet", "--link", &link]), &s.logs[1])?;
                started.push((s, p, Some(c)));
            }
        }
    }
    let mut results = Vec::new();
    for (s, p, c) in started {
        // The controller ends first (the plant acknowledges its report, then writes its files).
        let controller = c.map(|c| reap(c, &s.logs[1])).transpose()?;
        let plant = reap(p, &s.logs[0])?;
        let (rate, simulated_s, steps) = rate_of(&s.out)?;
        results.push(RunResult { rate, simulated_s, steps, plant, controller });
    }
    Ok(results)
}

/// The runs of one case over the rounds.
#[derive(Debug, Default)]
struct Case {
    runs: Vec<Vec<RunResult>>,
}

impl Case {
    /// Per round, the mean rate of the runs that ran at once.
    fn rates(&self) -> Vec<f64> {
        self.runs.iter().map(|r| r.iter().map(|x| x.rate).sum::<f64>() / r.len() as f64).collect()
    }

    /// Mean wall time of the loop per controller period (µs).
    fn wall_per_period_us(&self) -> f64 {
        let all: Vec<&RunResult> = self.runs.iter().flatten().collect();
        let sum: f64 = all.iter().map(|r| r.simulated_s / r.rate / r.steps.max(1.0)).sum();
        sum * 1e6 / all.len().max(1) as f64
    }
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn rates_text(v: &[f64]) -> String {
    let each: Vec<String> = v.iter().map(|r| format!("{r:.0}")).collect();
    format!("×{:.0} [{}]", median(v), each.join(", "))
}

fn ratios(num: &[f64], den: &[f64]) -> Vec<f64> {
    num.iter().zip(den).map(|(a, b)| a / b).collect()
}

/// The four lockstep cases of one binary, and its real-time run.
#[derive(Debug, Default)]
struct Binary {
    one_alone: Case,
    two_alone: Case,
    one_pair: Case,
    two_pair: Case,
    realtime: Case,
}

/// Runs the benchmark and returns its report.
pub fn lockstep_bench(o: &LockstepBenchOptions) -> Result<String, BenchError> {
    let dir = tempfile::tempdir().map_err(|e| format!("temporary directory: {e}"))?;
    let mut n = 0;
    let mut exes = vec![("this build", o.exe.clone())];
    if let Some(b) = &o.baseline {
        exes.push(("baseline", b.clone()));
    }
    let mut bins: Vec<Binary> = exes.iter().map(|_| Binary::default()).collect();
    let lockstep: Vec<String> =
        o.duration_s.map_or_else(Vec::new, |d| vec!["--duration".into(), d.to_string()]);
    for round in 0..o.rounds {
        eprintln!("hil bench: round {} of {}", round + 1, o.rounds);
        for ((_, exe), b) in exes.iter().zip(bins.iter_mut()) {
            let d = dir.path();
            b.one_alone.runs.push(at_once(exe, Shape::One, 1, &lockstep, d, &mut n)?);
            b.two_alone.runs.push(at_once(exe, Shape::Two, 1, &lockstep, d, &mut n)?);
            b.one_pair.runs.push(at_once(exe, Shape::One, 2, &lockstep, d, &mut n)?);
            b.two_pair.runs.push(at_once(exe, Shape::Two, 2, &lockstep, d, &mut n)?);
        }
    }
    if o.realtime_speedup > 0.0 {
        // A short and a long run: the difference of their CPU times is the loop's, without the
        // processes' start-up.
        for duration in [o.realtime_duration_s / 4.0, o.realtime_duration_s] {
            let rt: Vec<String> = [
                "--clock".to_string(),
                "realtime".into(),
                "--speedup".into(),
                o.realtime_speedup.to_string(),
                "--duration".into(),
                duration.to_string(),
            ]
            .into();
            for ((_, exe), b) in exes.iter().zip(bins.iter_mut()) {
                b.realtime.runs.push(at_once(exe, Shape::Two, 1, &rt, dir.path(), &mut n)?);
            }
        }
    }
    let sim = bins.first().and_then(|b| b.one_alone.runs.first()).and_then(|r| r.first());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "lockstep, default scenario ({:.0} s simulated), {} rounds alternated; rate = simulated \
         time / loop wall time, median [each round]; \"two at once\": the mean of the two runs",
        sim.map_or(0.0, |r| r.simulated_s),
        o.rounds
    );
    for ((name, exe), b) in exes.iter().zip(&bins) {
        let _ = writeln!(s, "\n{name} ({})", exe.display());
        let (oa, ta, op, tp) =
            (b.one_alone.rates(), b.two_alone.rates(), b.one_pair.rates(), b.two_pair.rates());
        let _ = writeln!(s, "  one process, alone            {}", rates_text(&oa));
        let _ = writeln!(s, "  two processes, alone          {}", rates_text(&ta));
        let _ = writeln!(s, "  one process, two at once      {}", rates_text(&op));
        let _ = writeln!(s, "  two processes, two at once    {}", rates_text(&tp));
        let r = |v: Vec<f64>| {
            let each: Vec<String> = v.iter().map(|x| format!("{x:.2}")).collect();
            format!("{:.2} [{}]", median(&v), each.join(", "))
        };
        let _ = writeln!(s, "  ratio two/one, alone          {}", r(ratios(&ta, &oa)));
        let _ = writeln!(s, "  ratio two/one, two at once    {}", r(ratios(&tp, &op)));
        let _ = writeln!(s, "  wall time of the loop per controller period (µs):");
        for (what, case) in [
            ("one process, alone", &b.one_alone),
            ("two processes, alone", &b.two_alone),
            ("one process, two at once", &b.one_pair),
            ("two processes, two at once", &b.two_pair),
        ] {
            let _ = writeln!(s, "    {what:<28} {:7.2}", case.wall_per_period_us());
        }
        if let [Some(short), Some(long)] =
            [0, 1].map(|k| b.realtime.runs.get(k).and_then(|r| r.first()))
        {
            // Signed: under load the start-up's CPU time varies by more than a short loop's,
            // and a negative difference says so.
            let per = |f: fn(&RunResult) -> Duration| {
                (f(long).as_secs_f64() - f(short).as_secs_f64()) * 1e3
                    / (long.simulated_s - short.simulated_s).max(1e-9)
            };
            let _ = writeln!(
                s,
                "  real time ×{}, two processes: CPU per simulated s of the loop (runs of {} and \
                 {} s, difference): plant {:.3} ms, controller {:.3} ms",
                o.realtime_speedup,
                short.simulated_s,
                long.simulated_s,
                per(|r| r.plant.cpu),
                per(|r| r.controller.map_or(Duration::ZERO, |c| c.cpu)),
            );
        }
    }
    Ok(s)
}
