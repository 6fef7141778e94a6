//! The bounds a soak is judged by, as a pure function of the run's figures.
//!
//! The host of this virtual machine stops both vCPUs for 1–110 ms many times a minute, so the
//! tails of the 100 Hz loop's lateness measure the host. The timing bounds therefore compare the
//! daemon's loop with the bare timer probe of the same run: lateness p50 and p90 within 200 µs
//! of the probe's, p99 within 1.5× the probe's (or within 200 µs of it, where the probe's p99 is
//! below 400 µs: a run the host left quiet), missed ticks no more than the probe's plus 0.5 %
//! of all ticks. CPU time per tick p99.9 ≤ 200 µs, plus what the host added in the same run to
//! the probe's fixed workload of about a tick's length (its p99.9 − p50): this kernel charges
//! interrupts and the host's short vCPU stops to the running thread (see `probe`). Every other
//! bound is absolute: the robot's command success rate ≥ (1 − injected loss ratio) × (1 − the
//! probe's missed fraction) − 0.01, the loss being the targets dropped and those held back until
//! their successor had passed (a stale target is lost to the robot as a dropped one is), and
//! ≥ 0.95 with no injected faults; no limit clamp at the robot (nor at the daemon's final check);
//! resident memory growth < 1 MiB (daemon and joint server); every learned Ω within 1 %
//! of the demonstration's. A soak must also run to its end with every command answered.

/// The figures the bounds judge (lateness in µs, memory in KiB).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figures {
    /// The daemon loop's wake-up lateness p50, p90, p99 (µs).
    pub loop_late_us: [f64; 3],
    /// The probe's wake-up lateness p50, p90, p99 (µs).
    pub probe_late_us: [f64; 3],
    /// The daemon loop's missed deadlines, and all its deadlines (wake-ups + missed).
    pub loop_missed: (u64, u64),
    /// The probe's missed deadlines, and all its deadlines.
    pub probe_missed: (u64, u64),
    /// CPU time of a tick's work, p99.9 (µs).
    pub cpu_p999_us: f64,
    /// CPU time of the probe's fixed workload, p50 and p99.9 (µs).
    pub probe_work_cpu_us: [f64; 2],
    /// The joint server's command success rate (`None` if the link never came up).
    pub success_rate: Option<f64>,
    /// Targets the injector dropped / targets it was offered (0 without faults).
    pub target_drop_ratio: f64,
    /// Targets the injector held back until their successor had passed / targets offered: a
    /// target older than one applied is stale (applying it would move the arm backwards), so
    /// the robot loses these as it loses dropped ones.
    pub target_reorder_ratio: f64,
    /// Whether any fault was injected.
    pub faults_injected: bool,
    /// Targets the joint server clamped at a position or velocity limit.
    pub robot_clamps: u64,
    /// Targets the daemon's final limit check had to change.
    pub daemon_clamps: u64,
    /// Resident memory growth over the run (KiB) of the daemon and of the joint server.
    pub memory_growth_kib: [(&'static str, Option<i64>); 2],
    /// Each learning phase's learned Ω and the demonstration's (rad/s); `None` if it never locked.
    pub omegas: Vec<Option<(f64, f64)>>,
    /// Commands that got no reply, or an answer other than the one owed.
    pub commands_failed: u64,
    /// Whether the run reached its end (not interrupted, no process lost).
    pub completed: bool,
}

/// One bound: what is measured, its limit, and whether it holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bound {
    /// Short name, e.g. `late_p99`.
    pub name: String,
    /// The rule, in words.
    pub rule: String,
    /// The measured value.
    pub measured: f64,
    /// The limit it is held to.
    pub limit: f64,
    /// Whether it holds.
    pub pass: bool,
}

fn at_most(name: &str, rule: String, measured: f64, limit: f64) -> Bound {
    Bound {
        name: name.to_owned(),
        rule,
        measured,
        limit,
        pass: measured <= limit,
    }
}

fn at_least(name: &str, rule: String, measured: f64, limit: f64) -> Bound {
    Bound {
        name: name.to_owned(),
        rule,
        measured,
        limit,
        pass: measured >= limit,
    }
}

fn fraction((part, all): (u64, u64)) -> f64 {
    if all == 0 {
        0.0
    } else {
        part as f64 / all as f64
    }
}

/// Every bound, in the order the report prints them.
pub fn judge(f: &Figures) -> Vec<Bound> {
    let mut out = Vec::new();
    for (i, name) in ["late_p50", "late_p90"].into_iter().enumerate() {
        let q = ["p50", "p90"][i];
        out.push(at_most(
            name,
            format!("loop lateness {q} ≤ probe {q} + 200 µs"),
            f.loop_late_us[i],
            f.probe_late_us[i] + 200.0,
        ));
    }
    // The 1.5× of the p99 bound is meant for a p99 the host's pauses make 10–40 ms; in a run the host
    // left quiet the probe's p99 is a few µs, where 1.5× is finer than the scheduler's own
    // noise, so the 200 µs of the p50 and p90 bounds is the floor of the slack.
    let probe_p99 = f.probe_late_us[2];
    out.push(at_most(
        "late_p99",
        format!(
            "loop lateness p99 ≤ probe p99 + max(0.5 × probe p99, 200 µs) (probe {probe_p99:.0} µs)"
        ),
        f.loop_late_us[2],
        probe_p99 + (0.5 * probe_p99).max(200.0),
    ));
    let (_, all) = f.loop_missed;
    out.push(at_most(
        "missed",
        "loop missed ticks ≤ probe missed + 0.5 % of all ticks".to_owned(),
        f.loop_missed.0 as f64,
        f.probe_missed.0 as f64 + 0.005 * all as f64,
    ));
    let [work_p50, work_p999] = f.probe_work_cpu_us;
    let host = (work_p999 - work_p50).max(0.0);
    out.push(at_most(
        "cpu_p999",
        format!(
            "CPU time per tick p99.9 ≤ 200 µs + what the host added to the probe's fixed \
             workload ({work_p50:.0} µs: p99.9 − p50 = {host:.0} µs)"
        ),
        f.cpu_p999_us,
        200.0 + host,
    ));
    let probe_missed = fraction(f.probe_missed);
    let success = f.success_rate.unwrap_or(0.0);
    let lost = f.target_drop_ratio + f.target_reorder_ratio;
    out.push(at_least(
        "success_rate",
        format!(
            "robot command success ≥ (1 − injected loss {lost:.4} (drop {:.4} + held behind its \
             successor {:.4})) × (1 − probe missed {probe_missed:.4}) − 0.01",
            f.target_drop_ratio, f.target_reorder_ratio
        ),
        success,
        (1.0 - lost) * (1.0 - probe_missed) - 0.01,
    ));
    if !f.faults_injected {
        out.push(at_least(
            "success_rate_clean",
            "robot command success ≥ 0.95 with no injected faults".to_owned(),
            success,
            0.95,
        ));
    }
    out.push(at_most(
        "robot_clamps",
        "no target clamped at a limit by the robot".to_owned(),
        f.robot_clamps as f64,
        0.0,
    ));
    out.push(at_most(
        "daemon_clamps",
        "no target changed by the daemon's final limit check".to_owned(),
        f.daemon_clamps as f64,
        0.0,
    ));
    for (who, growth) in f.memory_growth_kib {
        out.push(at_most(
            &format!("memory_{who}"),
            format!("{who} resident memory growth < 1 MiB (KiB; unmeasured counts as broken)"),
            growth.map_or(f64::INFINITY, |g| g as f64),
            1023.0,
        ));
    }
    if f.omegas.is_empty() {
        out.push(at_most(
            "omega",
            "learned Ω within 1 % of the demonstration's: no learning phase ended".to_owned(),
            f64::INFINITY,
            0.01,
        ));
    }
    for (i, omega) in f.omegas.iter().enumerate() {
        let (error, rule) = match omega {
            Some((learned, input)) => (
                (learned / input - 1.0).abs(),
                format!(
                    "learning phase {}: |Ω {learned:.4} / {input:.4} − 1| ≤ 1 %",
                    i + 1
                ),
            ),
            None => (
                f64::INFINITY,
                format!("learning phase {}: the clocks never locked", i + 1),
            ),
        };
        out.push(at_most(&format!("omega_{}", i + 1), rule, error, 0.01));
    }
    out.push(at_most(
        "commands",
        "every command answered as owed".to_owned(),
        f.commands_failed as f64,
        0.0,
    ));
    out.push(at_least(
        "completed",
        "the run reached its end with every process".to_owned(),
        f64::from(u8::from(f.completed)),
        1.0,
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn healthy() -> Figures {
        Figures {
            loop_late_us: [60.0, 400.0, 12_000.0],
            probe_late_us: [50.0, 300.0, 11_000.0],
            loop_missed: (120, 60_000),
            probe_missed: (110, 60_000),
            cpu_p999_us: 90.0,
            probe_work_cpu_us: [60.0, 90.0],
            success_rate: Some(0.94),
            target_drop_ratio: 0.04,
            target_reorder_ratio: 0.01,
            faults_injected: true,
            robot_clamps: 0,
            daemon_clamps: 0,
            memory_growth_kib: [("daemon", Some(12)), ("sim", Some(0))],
            omegas: vec![Some((6.29, 2.0 * std::f64::consts::PI))],
            commands_failed: 0,
            completed: true,
        }
    }

    fn broken(f: &Figures) -> Vec<String> {
        judge(f)
            .into_iter()
            .filter(|b| !b.pass)
            .map(|b| b.name)
            .collect()
    }

    #[test]
    fn a_healthy_run_passes_every_bound() {
        let f = healthy();
        assert_eq!(broken(&f), Vec::<String>::new());
        // The clean-run success bound applies only without faults.
        assert!(judge(&f).iter().all(|b| b.name != "success_rate_clean"));
    }

    #[test]
    fn each_bound_breaks_on_its_own_figure() {
        type Breaks = Box<dyn Fn(&mut Figures)>;
        let cases: Vec<(&str, Breaks)> = vec![
            ("late_p50", Box::new(|f| f.loop_late_us[0] = 251.0)),
            ("late_p90", Box::new(|f| f.loop_late_us[1] = 501.0)),
            ("late_p99", Box::new(|f| f.loop_late_us[2] = 16_501.0)),
            (
                "late_p99",
                Box::new(|f| {
                    f.probe_late_us = [0.0, 0.0, 8.0];
                    f.loop_late_us = [0.0, 0.0, 208.5];
                }),
            ),
            // 110 + 0.5 % of 60 000 = 410.
            ("missed", Box::new(|f| f.loop_missed.0 = 411)),
            // 200 µs + (90 − 60) µs the host added to the probe's workload.
            ("cpu_p999", Box::new(|f| f.cpu_p999_us = 230.5)),
            // (1 − 0.04 − 0.01)(1 − 110/60 000) − 0.01 = 0.93826…
            ("success_rate", Box::new(|f| f.success_rate = Some(0.938))),
            ("robot_clamps", Box::new(|f| f.robot_clamps = 1)),
            ("daemon_clamps", Box::new(|f| f.daemon_clamps = 2)),
            (
                "memory_daemon",
                Box::new(|f| f.memory_growth_kib[0].1 = Some(1024)),
            ),
            ("memory_sim", Box::new(|f| f.memory_growth_kib[1].1 = None)),
            (
                "omega_1",
                Box::new(|f| f.omegas[0] = Some((6.35, 2.0 * std::f64::consts::PI))),
            ),
            ("omega_2", Box::new(|f| f.omegas.push(None))),
            ("omega", Box::new(|f| f.omegas.clear())),
            ("commands", Box::new(|f| f.commands_failed = 1)),
            ("completed", Box::new(|f| f.completed = false)),
        ];
        for (name, breaks) in cases {
            let mut f = healthy();
            breaks(&mut f);
            assert_eq!(broken(&f), vec![name.to_owned()], "{name}");
        }
    }

    #[test]
    fn the_cpu_bound_grows_by_what_the_host_added_to_the_probe_s_workload_only() {
        let mut f = healthy();
        f.cpu_p999_us = 450.0;
        f.probe_work_cpu_us = [60.0, 320.0];
        assert_eq!(broken(&f), Vec::<String>::new());
        f.probe_work_cpu_us = [60.0, 240.0];
        assert_eq!(broken(&f), vec!["cpu_p999".to_owned()]);
        // A probe whose tail is below its median (an empty one) adds nothing.
        f.cpu_p999_us = 200.5;
        f.probe_work_cpu_us = [0.0, 0.0];
        assert_eq!(broken(&f), vec!["cpu_p999".to_owned()]);
    }

    #[test]
    fn a_reordered_target_counts_as_lost() {
        // 4 % dropped and 1 % reordered: (1 − 0.05)(1 − 110/60 000) − 0.01 = 0.93826…
        let mut f = healthy();
        f.success_rate = Some(0.945);
        assert_eq!(broken(&f), Vec::<String>::new());
        // Were the reordered ones not lost, 0.945 would be short of 0.94824….
        f.target_reorder_ratio = 0.0;
        assert_eq!(broken(&f), vec!["success_rate".to_owned()]);
    }

    #[test]
    fn without_faults_the_success_rate_must_reach_95_percent() {
        let mut f = healthy();
        f.faults_injected = false;
        f.target_drop_ratio = 0.0;
        f.target_reorder_ratio = 0.0;
        // A host that made the probe miss 5 % of its ticks: the general bound asks for 0.94 only.
        f.probe_missed = (3_000, 60_000);
        f.loop_missed = (3_000, 60_000);
        f.success_rate = Some(0.949);
        assert_eq!(broken(&f), vec!["success_rate_clean".to_owned()]);
        f.success_rate = Some(0.96);
        assert!(broken(&f).is_empty());
    }
}
