//! `rhythm feed SOURCE --to ADDR`: turns a pipe, a recording, a synthetic movement, a mouse or a
//! Wii Remote into InputSample datagrams for the daemon (see docs/FEED.md).
//!
//! Devices and files are opened before anything is sent, so a wrong path fails at once. The
//! source runs on a worker thread; Ctrl-C (or SIGTERM) stops it at its next sample and prints
//! the counts (a second Ctrl-C exits at once).

use anyhow::{Context, Result, anyhow, bail};
use rhythm_feed::clock::MonotonicClock;
use rhythm_feed::parse::line::LineFormat;
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::record::CsvRecorder;
use rhythm_feed::send::sender::{
    DEFAULT_BURST, DEFAULT_MAX_RATE, DEFAULT_QUEUE, SendConfig, SenderThread,
};
use rhythm_feed::send::stats::Stats;
use rhythm_feed::source::csv::{Playback, run_playback};
use rhythm_feed::source::evdev::{self, DeviceError, INPUT_DIR, OpenDevice, PERMISSION_FIX};
use rhythm_feed::source::stdin::{LinesOptions, feed_lines};
use rhythm_feed::source::synth::{self, DEFAULT_RATE, run_synth};
use rhythm_feed::{DEFAULT_DEVICE_ID, DEFAULT_TARGET};
use rhythm_signals::{HandParams, Synth};
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Arguments of `rhythm feed`.
#[derive(Debug, clap::Args)]
pub struct FeedArgs {
    /// Where the samples come from.
    #[command(subcommand)]
    pub source: Source,
    #[command(flatten)]
    pub send: SendArgs,
}

/// How samples are sent; valid after any source.
#[derive(Debug, Clone, clap::Args)]
pub struct SendArgs {
    /// Where to send (host:port): the daemon's input address.
    #[arg(long, value_name = "ADDR", global = true, default_value_t = DEFAULT_TARGET, value_parser = parse_addr)]
    pub to: SocketAddr,
    /// The `device` number stamped on every sample (the daemon maps devices to DOF).
    #[arg(long, value_name = "N", global = true, default_value_t = DEFAULT_DEVICE_ID)]
    pub device_id: u16,
    /// At most this many datagrams per second, on average.
    #[arg(long, value_name = "N", global = true, default_value_t = DEFAULT_MAX_RATE)]
    pub max_rate: f64,
    /// Datagrams that may go back to back before the rate applies.
    #[arg(long, value_name = "N", global = true, default_value_t = DEFAULT_BURST)]
    pub burst: u32,
    /// Capacity of the queue between the source and the sender, samples.
    #[arg(long, value_name = "N", global = true, default_value_t = DEFAULT_QUEUE)]
    pub queue: usize,
    /// What a full queue does [default: block for stdin and csv, drop-oldest for the others].
    #[arg(long, value_enum, global = true)]
    pub overflow: Option<OverflowArg>,
}

/// `--overflow`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OverflowArg {
    /// Wait for room: nothing is lost, the source slows down.
    Block,
    /// Discard the oldest queued sample: the freshest readings go.
    DropOldest,
    /// Discard the new sample.
    DropNewest,
}

impl From<OverflowArg> for Overflow {
    fn from(o: OverflowArg) -> Self {
        match o {
            OverflowArg::Block => Overflow::Block,
            OverflowArg::DropOldest => Overflow::DropOldest,
            OverflowArg::DropNewest => Overflow::DropNewest,
        }
    }
}

fn parse_addr(s: &str) -> Result<SocketAddr, String> {
    s.to_socket_addrs()
        .map_err(|e| format!("`{s}` is not a host:port address: {e}"))?
        .next()
        .ok_or_else(|| format!("`{s}` resolves to no address"))
}

/// A source of samples.
#[derive(Debug, clap::Subcommand)]
pub enum Source {
    /// One sample per line of standard input: numbers separated by spaces, tabs or commas.
    Stdin(StdinArgs),
    /// Play a recording back (the CSV format of `rhythm learn`) in real time.
    Csv(CsvArgs),
    /// A synthetic movement: the paper's signals, or hand-like circle, figure8, drums.
    Synth(SynthArgs),
    /// A Linux evdev mouse: its motion integrated into a position, sampled at a set rate.
    Mouse(MouseArgs),
    /// A Wii Remote through the hid-wiimote driver: IR pointer and accelerometer, 6 channels.
    Wiimote(WiimoteArgs),
    /// List the input devices and what each can be used for.
    List(ListArgs),
}

/// `rhythm feed stdin`.
#[derive(Debug, clap::Args)]
pub struct StdinArgs {
    /// The first number on each line is the device time in seconds (≥ 0, never decreasing);
    /// without it, a sample's time is when its line was read.
    #[arg(long)]
    pub timestamps: bool,
    /// Every line has this many channels (1–8); by default the first sample's count.
    #[arg(long, value_name = "N")]
    pub channels: Option<usize>,
}

/// `rhythm feed csv`.
#[derive(Debug, clap::Args)]
pub struct CsvArgs {
    /// The recording: header `t,<dof>,...`, t in seconds, never decreasing.
    pub file: PathBuf,
    /// Playback speed factor (2: twice as fast).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    pub speed: f64,
    /// Start again after the last row, until Ctrl-C.
    #[arg(long = "loop")]
    pub looping: bool,
}

/// `rhythm feed synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// fig3, fig4, fig6, fig7, fig8, fig9, fig10, fig14 (the paper's signals, exact, one
    /// channel), or circle, figure8, drums (hand-like, x and y in pixels).
    pub name: String,
    /// Samples per second.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE)]
    pub rate: f64,
    /// Duration; forever (until Ctrl-C) without it.
    #[arg(long, value_name = "S")]
    pub seconds: Option<f64>,
    /// Write the samples to this demonstration CSV (for `rhythm learn`) instead of sending.
    #[arg(long, value_name = "FILE", requires = "seconds")]
    pub csv: Option<PathBuf>,
    /// Seed of the jitter, the start phase and the noise.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Hand-like only: fundamental frequency, Hz [default: 1].
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// Hand-like only: amplitude, px [default: 150].
    #[arg(long, value_name = "PX")]
    pub amplitude: Option<f64>,
    /// Hand-like only: relative frequency jitter, the frequency stays within ±this [default: 0.05].
    #[arg(long, value_name = "FRACTION")]
    pub frequency_jitter: Option<f64>,
    /// Hand-like only: relative amplitude jitter [default: 0.1].
    #[arg(long, value_name = "FRACTION")]
    pub amplitude_jitter: Option<f64>,
    /// Hand-like only: sensor noise standard deviation, px [default: 0.5].
    #[arg(long, value_name = "PX")]
    pub noise: Option<f64>,
}

/// `rhythm feed mouse`.
#[derive(Debug, clap::Args)]
pub struct MouseArgs {
    /// The evdev device, e.g. /dev/input/event5; by default the first mouse in --input-dir.
    #[arg(long, value_name = "PATH")]
    pub device: Option<PathBuf>,
    /// Samples per second.
    #[arg(long, value_name = "HZ", default_value_t = evdev::DEFAULT_DEVICE_RATE)]
    pub rate: f64,
    /// Add a third channel with the buttons held (left 1 + right 2 + middle 4).
    #[arg(long)]
    pub buttons: bool,
    /// Take the mouse exclusively, so that it does not move the desktop pointer meanwhile.
    #[arg(long)]
    pub grab: bool,
    /// Where the evdev devices are.
    #[arg(long, value_name = "DIR", default_value = INPUT_DIR)]
    pub input_dir: PathBuf,
    /// Also write what is sent to this demonstration CSV (for `rhythm learn`), when the feed
    /// ends (Ctrl-C).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `rhythm feed wiimote`.
#[derive(Debug, clap::Args)]
pub struct WiimoteArgs {
    /// The remote's IR and/or accelerometer evdev device; by default the first of each in
    /// --input-dir. Repeat for both.
    #[arg(long, value_name = "PATH")]
    pub device: Vec<PathBuf>,
    /// Samples per second.
    #[arg(long, value_name = "HZ", default_value_t = evdev::DEFAULT_DEVICE_RATE)]
    pub rate: f64,
    /// Where the evdev devices are.
    #[arg(long, value_name = "DIR", default_value = INPUT_DIR)]
    pub input_dir: PathBuf,
    /// Also write what is sent to this demonstration CSV (for `rhythm learn`), when the feed
    /// ends (Ctrl-C); samples with a channel out of sight are left out, and counted.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `rhythm feed list`.
#[derive(Debug, clap::Args)]
pub struct ListArgs {
    /// Where the evdev devices are.
    #[arg(long, value_name = "DIR", default_value = INPUT_DIR)]
    pub input_dir: PathBuf,
}

/// Runs `rhythm feed`.
pub fn run(args: FeedArgs) -> Result<()> {
    match args.source {
        Source::List(l) => list(&l),
        Source::Synth(s) if s.csv.is_some() => write_synth_csv(&s),
        source => stream(source, &args.send),
    }
}

fn list(args: &ListArgs) -> Result<()> {
    let candidates = match evdev::list(&args.input_dir) {
        Ok(c) => c,
        Err(e @ DeviceError::NoInputDir { .. }) => {
            println!("{e}");
            return Ok(());
        }
        Err(e) => return Err(e.into()),
    };
    if candidates.is_empty() {
        println!("{}: no event devices", args.input_dir.display());
        return Ok(());
    }
    let mut denied = false;
    for c in &candidates {
        match &c.probe {
            Err(DeviceError::PermissionDenied { path }) => {
                denied = true;
                println!("{}  permission denied", path.display());
            }
            _ => println!("{c}"),
        }
    }
    if denied {
        println!("\nTo read the devices marked `permission denied`, {PERMISSION_FIX}.");
    }
    Ok(())
}

fn hand_params(s: &SynthArgs) -> Option<HandParams> {
    let given = [
        s.frequency,
        s.amplitude,
        s.frequency_jitter,
        s.amplitude_jitter,
        s.noise,
    ];
    if given.iter().all(Option::is_none) {
        return None;
    }
    let d = HandParams::default();
    Some(HandParams {
        frequency: s.frequency.unwrap_or(d.frequency),
        amplitude: s.amplitude.unwrap_or(d.amplitude),
        frequency_jitter: s.frequency_jitter.unwrap_or(d.frequency_jitter),
        amplitude_jitter: s.amplitude_jitter.unwrap_or(d.amplitude_jitter),
        noise: s.noise.unwrap_or(d.noise),
        ..d
    })
}

fn synth(s: &SynthArgs) -> Result<Synth> {
    Ok(Synth::new(&s.name, hand_params(s), s.seed)?)
}

fn write_synth_csv(s: &SynthArgs) -> Result<()> {
    let synth = synth(s)?;
    let path = s.csv.as_ref().expect("called with --csv");
    let seconds = s.seconds.expect("clap requires --seconds with --csv");
    let rows = synth::write_csv(&synth, s.rate, seconds, path)
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "wrote {rows} rows of {} ({} at {} Hz) to {}",
        synth.name(),
        synth.channel_names().join(", "),
        s.rate,
        path.display()
    );
    Ok(())
}

/// A source ready to run on the worker thread.
type Job = Box<dyn FnOnce(&mut Outlet<'_>) -> Result<()> + Send>;

/// Where to record what is sent, and the channels' names.
type Record = Option<(PathBuf, Vec<&'static str>)>;

/// The CSV to record into (`--csv` of `mouse` and `wiimote`), with the source's channel names.
fn record_of(source: &Source) -> Record {
    match source {
        Source::Mouse(a) => a.csv.clone().map(|p| {
            let mut names = vec!["x", "y"];
            if a.buttons {
                names.push("buttons");
            }
            (p, names)
        }),
        Source::Wiimote(a) => a
            .csv
            .clone()
            .map(|p| (p, rhythm_feed::parse::event::WIIMOTE_CHANNELS.to_vec())),
        _ => None,
    }
}

/// Opens what the source needs and describes it, before anything is sent.
fn prepare(source: Source, send: &SendArgs) -> Result<(Job, Overflow, String)> {
    Ok(match source {
        Source::Stdin(a) => {
            let format = LineFormat {
                timestamps: a.timestamps,
                channels: a.channels,
            };
            let job: Job = Box::new(move |out| {
                let options = LinesOptions {
                    input: "stdin".into(),
                    format,
                };
                let stdin = std::io::stdin().lock();
                feed_lines(
                    stdin,
                    &options,
                    out,
                    &MonotonicClock::new(),
                    &mut std::io::stderr(),
                )?;
                Ok(())
            });
            (job, Overflow::Block, "stdin".into())
        }
        Source::Csv(a) => {
            let demo = crate::bundled::read_demo(&a.file)?;
            let playback = Playback::new(demo, a.speed, a.looping)
                .with_context(|| format!("{}", a.file.display()))?;
            if playback.row_rate() > send.max_rate {
                eprintln!(
                    "rhythm feed: warning: {} has {:.0} rows/s at speed {}, more than --max-rate {}: \
                     the playback will fall behind (or drop rows with --overflow drop-oldest)",
                    a.file.display(),
                    playback.row_rate(),
                    a.speed,
                    send.max_rate
                );
            }
            let what = format!(
                "{} ({} rows of {}{}{})",
                a.file.display(),
                playback.demo().t.len(),
                playback.demo().names.join(", "),
                if a.speed == 1.0 {
                    String::new()
                } else {
                    format!(", speed {}", a.speed)
                },
                if a.looping { ", looping" } else { "" }
            );
            let job: Job =
                Box::new(move |out| Ok(run_playback(&playback, out, &MonotonicClock::new())?));
            (job, Overflow::Block, what)
        }
        Source::Synth(a) => {
            let synth = synth(&a)?;
            rhythm_feed::source::pace::check_rate(a.rate)?;
            let what = format!(
                "synth {} ({} at {} Hz{})",
                synth.name(),
                synth.channel_names().join(", "),
                a.rate,
                match a.seconds {
                    Some(s) => format!(", {s} s"),
                    None => String::new(),
                }
            );
            let (rate, seconds) = (a.rate, a.seconds);
            let job: Job = Box::new(move |out| {
                Ok(run_synth(
                    &synth,
                    rate,
                    seconds,
                    out,
                    &MonotonicClock::new(),
                )?)
            });
            (job, Overflow::DropOldest, what)
        }
        Source::Mouse(a) => {
            rhythm_feed::source::pace::check_rate(a.rate)?;
            let dev = evdev::find_mouse(a.device.as_deref(), &a.input_dir)?;
            let what = format!(
                "mouse {} at {} Hz",
                describe(std::slice::from_ref(&dev)),
                a.rate
            );
            let job: Job =
                Box::new(move |out| Ok(evdev::run_mouse(dev, a.rate, a.buttons, a.grab, out)?));
            (job, Overflow::DropOldest, what)
        }
        Source::Wiimote(a) => {
            rhythm_feed::source::pace::check_rate(a.rate)?;
            if a.device.len() > 2 {
                bail!("--device: at most two, the remote's IR and accelerometer devices");
            }
            let devs = evdev::find_wiimote(&a.device, &a.input_dir)?;
            let what = format!("Wii Remote {} at {} Hz", describe(&devs), a.rate);
            let job: Job = Box::new(move |out| Ok(evdev::run_wiimote(devs, a.rate, out)?));
            (job, Overflow::DropOldest, what)
        }
        Source::List(_) => unreachable!("handled before"),
    })
}

fn describe(devices: &[OpenDevice]) -> String {
    devices
        .iter()
        .map(|d| format!("{} (\"{}\")", d.path.display(), d.name))
        .collect::<Vec<_>>()
        .join(" + ")
}

fn stream(source: Source, send: &SendArgs) -> Result<()> {
    let record = record_of(&source);
    let (job, default_overflow, what) = prepare(source, send)?;
    let recorder = match &record {
        Some((path, names)) => Some(CsvRecorder::create(path, names)?),
        None => None,
    };
    let config = SendConfig {
        target: send.to,
        max_rate: send.max_rate,
        burst: send.burst,
        queue: send.queue,
        overflow: send.overflow.map_or(default_overflow, Overflow::from),
    };
    // A second signal while the first is being handled ends the process at once.
    let stop = rhythm_rt::signal::stop_on_signals().context("installing the Ctrl-C handler")?;
    let (queue, feeder) = SenderThread::start_recording(&config, recorder)?;
    eprintln!(
        "rhythm feed: {what} → {} (device {}, at most {} datagrams/s, queue of {} that {})",
        config.target,
        send.device_id,
        config.max_rate,
        config.queue,
        match config.overflow {
            Overflow::Block => "blocks when full",
            Overflow::DropOldest => "drops the oldest when full",
            Overflow::DropNewest => "drops the newest when full",
        }
    );
    let counters = feeder.counters().clone();
    let (device_id, worker_stop) = (send.device_id, stop.clone());
    let worker = std::thread::Builder::new()
        .name("feed-source".into())
        .spawn(move || {
            let mut out = Outlet::new(device_id, &queue, &counters, &worker_stop);
            job(&mut out)
        })
        .context("starting the source thread")?;
    // Wait for the source to end, or for a signal; a source blocked in a read (stdin) is left
    // behind when the process exits.
    let mut stopped_at = None;
    while !worker.is_finished() {
        if stop.load(Ordering::Relaxed) {
            let since = *stopped_at.get_or_insert_with(Instant::now);
            if since.elapsed() > Duration::from_millis(500) {
                eprintln!(
                    "rhythm feed: stopped; {}",
                    summary(&feeder.stats(), send.to)
                );
                return Ok(());
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let result = worker
        .join()
        .map_err(|_| anyhow!("the source thread panicked"))?;
    let (stats, recorder) = feeder.finish_recording();
    eprintln!(
        "rhythm feed: {}{}",
        if stop.load(Ordering::Relaxed) {
            "stopped; "
        } else {
            ""
        },
        summary(&stats, send.to)
    );
    if let (Some((path, _)), Some(r)) = (&record, recorder) {
        let done = r.commit()?;
        eprintln!(
            "rhythm feed: recorded {} samples to {}{}",
            done.rows,
            path.display(),
            if done.skipped > 0 {
                format!(" ({} left out: a channel had no reading)", done.skipped)
            } else {
                String::new()
            }
        );
    }
    result
}

fn summary(s: &Stats, to: SocketAddr) -> String {
    let mut parts = vec![format!("sent {} datagrams to {to}", s.sent)];
    if s.refused > 0 {
        parts.push(format!(
            "{to} refused datagrams {} times (ICMP port unreachable: is anything listening \
             there?)",
            s.refused
        ));
    }
    if s.dropped > 0 {
        parts.push(format!("{} samples dropped (queue full)", s.dropped));
    }
    if s.send_errors > 0 {
        parts.push(format!(
            "{} send errors (last: {})",
            s.send_errors,
            s.last_send_error.as_deref().unwrap_or("?")
        ));
    }
    if s.malformed > 0 {
        parts.push(format!(
            "{} malformed lines skipped (first at line {}, last at line {})",
            s.malformed, s.first_malformed, s.last_malformed
        ));
    }
    if s.skipped_ticks > 0 {
        parts.push(format!("{} late ticks skipped", s.skipped_ticks));
    }
    if s.events_dropped > 0 {
        parts.push(format!("{} device events lost", s.events_dropped));
    }
    parts.join("; ")
}
