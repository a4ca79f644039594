//! The real-time conditions of a loop: `SCHED_FIFO` with a priority, memory locked
//! (`mlockall`) and the CPUs a loop's thread may run on; asked for by the user, granted or refused
//! by the operating system. A refusal is a warning on stderr and the run goes on under what the
//! thread has; what was in force is read back from the kernel and reported, with the machine
//! (kernel, CPU model, load average at the start), so a timing result can be told apart from the
//! machine's other load.

use serde::{Deserialize, Serialize};

/// What the user asked for (`--rt-priority`, `--mlockall`, `--plant-cpu`, `--controller-cpu`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RtRequest {
    /// Run each loop's thread under `SCHED_FIFO` at this priority (1–99).
    pub fifo_priority: Option<u8>,
    /// Lock the process's memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`), so no page fault of a
    /// paged-out page stalls a loop.
    pub lock_memory: bool,
    /// The CPUs the plant loop's thread may run on (empty: any).
    pub plant_cpus: Vec<usize>,
    /// The CPUs the controller loop's thread may run on (empty: any).
    pub controller_cpus: Vec<usize>,
}

impl RtRequest {
    /// Whether anything is asked for.
    pub fn is_empty(&self) -> bool {
        *self == RtRequest::default()
    }
}

/// The request of this process, set once by the command line before a run (one per process,
/// as memory locking is: [`crate::engine::stop`] is the same kind of setting), read by every
/// real-time loop when it starts.
static REQUEST: std::sync::Mutex<Option<RtRequest>> = std::sync::Mutex::new(None);

/// Sets the real-time conditions the loops of this process ask for.
pub fn set_request(r: RtRequest) {
    *REQUEST.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
}

/// The real-time conditions the loops of this process ask for (none unless set).
pub fn request() -> RtRequest {
    REQUEST.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone().unwrap_or_default()
}

/// Applies this process's request for the loop `which` ("plant loop" or "controller loop") to
/// the calling thread, prints each refusal, and returns what is in force and the refusals.
pub fn apply_request(controller: bool) -> (ThreadConditions, Vec<String>) {
    let r = request();
    let (locked, lock_warning) = lock_memory(r.lock_memory);
    let (who, cpus) = if controller {
        ("controller loop", &r.controller_cpus)
    } else {
        ("plant loop", &r.plant_cpus)
    };
    let (granted, mut warnings) = apply_to_this_thread(r.fifo_priority, cpus, locked, who);
    warnings.extend(lock_warning);
    warn(&warnings);
    (granted, warnings)
}

/// What was in force for one loop's thread, read back from the kernel after the request.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ThreadConditions {
    /// `SCHED_FIFO`'s priority, `None` under any other policy (normally `SCHED_OTHER`).
    pub fifo_priority: Option<u8>,
    /// Whether the process's memory is locked.
    pub memory_locked: bool,
    /// The CPUs the thread may run on, as a mask of CPUs 0–63 (the kernel's affinity read back).
    pub cpu_mask: u64,
}

impl ThreadConditions {
    /// The name of the scheduling policy in force.
    pub fn policy(&self) -> &'static str {
        if self.fifo_priority.is_some() { "SCHED_FIFO" } else { "SCHED_OTHER" }
    }

    /// The CPUs of [`ThreadConditions::cpu_mask`].
    pub fn cpus(&self) -> Vec<usize> {
        (0..64).filter(|k| self.cpu_mask >> k & 1 == 1).collect()
    }
}

/// Whether this process's memory has been locked (it stays locked: `MCL_FUTURE`).
static LOCKED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Locks the process's memory if `lock` and it is not locked yet; returns whether it is locked,
/// and a warning when the OS refused.
pub fn lock_memory(lock: bool) -> (bool, Option<String>) {
    use std::sync::atomic::Ordering;
    if !lock || LOCKED.load(Ordering::Relaxed) {
        return (LOCKED.load(Ordering::Relaxed), None);
    }
    use nix::sys::mman::{MlockAllFlags, mlockall};
    match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
        Ok(()) => {
            LOCKED.store(true, Ordering::Relaxed);
            (true, None)
        }
        Err(e) => (false, Some(format!("--mlockall refused ({e}): memory is not locked"))),
    }
}

/// Locks the memory if this process's request asks for it, before a loop's clock starts (the
/// first lock takes milliseconds, which would make the first period late); a refusal is left
/// for the loop to report.
pub fn lock_requested_memory() {
    let _ = lock_memory(request().lock_memory);
}

/// Applies `fifo_priority` and `cpus` to the calling thread (`who` names its loop in the
/// warnings) and reads back what is in force. Every refusal is returned as a warning; nothing
/// fails.
pub fn apply_to_this_thread(
    fifo_priority: Option<u8>,
    cpus: &[usize],
    memory_locked: bool,
    who: &str,
) -> (ThreadConditions, Vec<String>) {
    let mut warnings = Vec::new();
    if !cpus.is_empty()
        && let Err(e) = set_affinity(cpus)
    {
        warnings.push(format!("{who}: CPUs {cpus:?} refused ({e}): the thread runs on any CPU"));
    }
    if let Some(p) = fifo_priority
        && let Err(e) = set_fifo(p)
    {
        warnings.push(format!(
            "{who}: SCHED_FIFO priority {p} refused ({e}): the thread runs under SCHED_OTHER"
        ));
    }
    let granted =
        ThreadConditions { fifo_priority: fifo_now(), memory_locked, cpu_mask: cpu_mask_now() };
    (granted, warnings)
}

fn set_affinity(cpus: &[usize]) -> Result<(), String> {
    use nix::sched::{CpuSet, sched_setaffinity};
    use nix::unistd::Pid;
    let mut set = CpuSet::new();
    for &c in cpus {
        set.set(c).map_err(|e| format!("CPU {c}: {e}"))?;
    }
    // Pid 0 is the calling thread.
    sched_setaffinity(Pid::from_raw(0), &set).map_err(|e| e.to_string())
}

fn cpu_mask_now() -> u64 {
    use nix::sched::sched_getaffinity;
    use nix::unistd::Pid;
    let Ok(set) = sched_getaffinity(Pid::from_raw(0)) else { return 0 };
    (0..64).filter(|&k| set.is_set(k).unwrap_or(false)).fold(0, |m, k| m | 1 << k)
}

fn set_fifo(priority: u8) -> Result<(), String> {
    use thread_priority::unix::{
        RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
        thread_native_id,
    };
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    let value = ThreadPriorityValue::try_from(priority)?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| match e {
        thread_priority::Error::OS(code) => nix::errno::Errno::from_raw(code).to_string(),
        other => other.to_string(),
    })
}

fn fifo_now() -> Option<u8> {
    use thread_priority::unix::{
        RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, thread_native_id,
        thread_schedule_policy_param,
    };
    match thread_schedule_policy_param(thread_native_id()) {
        Ok((ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo), p)) => {
            u8::try_from(p.sched_priority).ok()
        }
        _ => None,
    }
}

/// The machine a run ran on, read at its start.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// The kernel's release (`/proc/sys/kernel/osrelease`).
    pub kernel: String,
    /// The CPU's model name (`/proc/cpuinfo`).
    pub cpu_model: String,
    /// CPUs online.
    pub cpus_online: usize,
    /// The load average over 1, 5 and 15 minutes at the start (`/proc/loadavg`).
    pub load_average: [f64; 3],
}

impl Machine {
    /// Reads the machine's description; what cannot be read is left empty (or zero).
    pub fn read() -> Machine {
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let cpu_model = read("/proc/cpuinfo")
            .lines()
            .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split(':').nth(1)))
            .map_or_else(String::new, |m| m.trim().to_string());
        let loads: Vec<f64> = read("/proc/loadavg")
            .split_whitespace()
            .take(3)
            .filter_map(|x| x.parse().ok())
            .collect();
        Machine {
            kernel: read("/proc/sys/kernel/osrelease").trim().to_string(),
            cpu_model,
            cpus_online: std::thread::available_parallelism().map_or(0, |n| n.get()),
            load_average: [0, 1, 2].map(|k| loads.get(k).copied().unwrap_or(0.0)),
        }
    }
}

/// What was in force for a real-time run: per loop, and the machine.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Conditions {
    /// What was asked for.
    pub requested: RtRequest,
    /// The plant loop's thread.
    pub plant: ThreadConditions,
    /// The controller loop's thread (`None` before its report arrived).
    pub controller: Option<ThreadConditions>,
    /// The machine, at the start.
    pub machine: Machine,
    /// The refusals this process met (a controller in another process prints its own).
    pub warnings: Vec<String>,
}

/// Prints each warning on stderr.
pub fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("hil: warning: {w}; the run goes on");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CPU 63 does not exist on the machines this runs on (a 64-CPU machine would grant it and
    /// the check of the warning is skipped there): the affinity is refused with a warning, the
    /// thread keeps what it had, and the read-back reports it.
    #[test]
    fn a_refused_cpu_warns_and_reports_what_is_in_force() {
        std::thread::spawn(|| {
            let before = cpu_mask_now();
            let (g, w) = apply_to_this_thread(None, &[63], false, "test");
            if before >> 63 & 1 == 0 {
                assert_eq!(w.len(), 1, "{w:?}");
                assert!(w[0].contains("CPUs [63] refused"), "{w:?}");
                assert_eq!(g.cpu_mask, before);
            }
            assert_eq!(g.policy(), "SCHED_OTHER");
            // CPU 0 is granted wherever the process may run on it.
            if before & 1 == 1 {
                let (g, w) = apply_to_this_thread(None, &[0], false, "test");
                assert!(w.is_empty(), "{w:?}");
                assert_eq!(g.cpus(), vec![0]);
            }
        })
        .join()
        .unwrap();
        let m = Machine::read();
        assert!(!m.kernel.is_empty() && m.cpus_online > 0, "{m:?}");
    }

    /// SCHED_FIFO is granted or refused by the OS; either way the read-back says which, and a
    /// refusal is a warning.
    #[test]
    fn fifo_is_reported_as_granted_or_refused() {
        std::thread::spawn(|| {
            let (g, w) = apply_to_this_thread(Some(10), &[], false, "test");
            match g.fifo_priority {
                Some(p) => assert!(p == 10 && w.is_empty(), "{g:?} {w:?}"),
                None => assert!(w[0].contains("SCHED_FIFO priority 10 refused"), "{w:?}"),
            }
        })
        .join()
        .unwrap();
    }
}
