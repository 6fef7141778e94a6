//! `rhythm soak`: the simulated arm, the daemon and a lossy feeder together for a while, with
//! hot switches and modulations, beside a bare timer probe; prints and writes a JSON report and
//! fails naming every bound that broke (the `rhythm-soak` crate).

use super::ConfigArgs;
use anyhow::{Context, Result, anyhow, bail};
use rhythm_soak::{Profile, SoakOptions};
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `rhythm soak`.
#[derive(Debug, clap::Args)]
pub struct SoakArgs {
    /// How long to run: seconds, or with a unit, e.g. `90s`, `10m`, `1h`.
    #[arg(long, default_value = "60s", value_name = "D", value_parser = parse_duration)]
    pub duration: Duration,
    /// Fault profile of every link (input, targets, states): `none`, or `lossy` (5 % drop,
    /// 1 % duplicate, 1 % reorder, 2 ms jitter).
    #[arg(long, default_value = "lossy", value_name = "PROFILE")]
    pub faults: String,
    /// Seed of the schedule of switches, the demonstration's noise and the faults.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep every core busy with a third process for the whole run.
    #[arg(long)]
    pub load: bool,
    /// Directory for the daemon's configuration and store, the logs and the joint server's
    /// report.
    #[arg(long, default_value = "out/soak", value_name = "DIR")]
    pub out: PathBuf,
    /// Where to write the JSON report [default: DIR/report.json].
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Frequency of the demonstration (a figure-8 of steady tempo), Hz.
    #[arg(long, default_value_t = 1.0, value_name = "HZ")]
    pub frequency: f64,
    /// Longest wait for the clocks to lock in a learning phase, s.
    #[arg(long = "lock-timeout", default_value_t = 30.0, value_name = "S")]
    pub lock_timeout: f64,
    /// Run as the load process (started by `--load`): busy threads until `--duration` or until
    /// the parent exits.
    #[arg(long = "load-worker", hide = true)]
    pub load_worker: bool,
    /// Busy threads of the load [default: one per core].
    #[arg(long = "load-threads", hide = true, value_name = "N")]
    pub load_threads: Option<usize>,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// `90`, `90s`, `10m`, `1h`, `1.5m` as a duration.
fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let (number, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => t.split_at(i),
        None => (t, "s"),
    };
    let scale = match unit {
        "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        _ => return Err(format!("`{text}`: the unit must be s, m or h")),
    };
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a duration (e.g. 60s, 10m)"))?;
    let seconds = value * scale;
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 7.0 * 86_400.0) {
        return Err(format!("`{text}`: expected more than 0 and at most a week"));
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// Runs the soak (or, with `--load-worker`, the load).
pub fn run(args: SoakArgs) -> Result<()> {
    let threads = args.load_threads.unwrap_or_else(rhythm_soak::load::cores);
    if args.load_worker {
        rhythm_soak::load::burn(threads, args.duration);
        return Ok(());
    }
    let profile = Profile::named(&args.faults).map_err(|e| anyhow!(e))?;
    if !(args.lock_timeout.is_finite() && (5.0..=600.0).contains(&args.lock_timeout)) {
        bail!(
            "--lock-timeout must be 5 to 600 s, got {}",
            args.lock_timeout
        );
    }
    let config = args.config.load()?;
    let report_path = args
        .report
        .clone()
        .unwrap_or_else(|| args.out.join("report.json"));
    let written = [
        "rhythm.toml",
        "sim.log",
        "daemon.log",
        "load.log",
        "sim.json",
    ]
    .map(|name| args.out.join(name));
    let mut outputs: Vec<(&str, &std::path::Path)> =
        written.iter().map(|p| ("--out", p.as_path())).collect();
    outputs.push(("--report", report_path.as_path()));
    rhythm_io::distinct(
        &super::daemon_inputs(&args.config, &config.daemon),
        &outputs,
    )?;
    // The first signal ends the soak early with its report; a second ends the process.
    let interrupt =
        rhythm_rt::signal::stop_on_signals().context("cannot install signal handlers")?;
    let opts = SoakOptions {
        duration: args.duration,
        profile,
        seed: args.seed,
        load_threads: if args.load { threads } else { 0 },
        out: args.out.clone(),
        exe: std::env::current_exe().context("cannot find the rhythm binary")?,
        daemon: config.daemon,
        learner: config.learner,
        demo_hz: args.frequency,
        lock_timeout: Duration::from_secs_f64(args.lock_timeout),
        interrupt,
    };
    let report = rhythm_soak::run(&opts)?;
    let json = serde_json::to_string_pretty(&report)?;
    let path = report_path;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    rhythm_io::AtomicFile::write(&path, format!("{json}\n").as_bytes())
        .context("cannot write the report")?;
    writeln!(std::io::stdout().lock(), "{json}")?;
    eprintln!("soak: bounds ({}):", path.display());
    for line in report.bound_lines() {
        eprintln!("  {line}");
    }
    if let Some(problem) = &report.run.problem {
        eprintln!("soak: {problem}");
    }
    if report.pass {
        eprintln!("soak: every bound held");
        Ok(())
    } else {
        bail!(
            "{} bound(s) broken: {}",
            report.broken.len(),
            report.broken.join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_take_seconds_minutes_and_hours() {
        assert_eq!(parse_duration("60"), Ok(Duration::from_secs(60)));
        assert_eq!(parse_duration("90s"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_duration("10m"), Ok(Duration::from_secs(600)));
        assert_eq!(parse_duration("1.5m"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_duration("1h"), Ok(Duration::from_secs(3600)));
        assert!(parse_duration("10d").unwrap_err().contains("unit"));
        assert!(parse_duration("abc").is_err());
        assert!(parse_duration("0s").is_err());
    }
}
