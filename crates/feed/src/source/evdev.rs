//! Linux evdev input devices: finding them (`rhythm feed list`), explaining why one cannot be
//! used and how to fix it, and running the `mouse` and `wiimote` sources on them.
//!
//! Each device is read by a thread of its own that forwards its events through a bounded queue
//! ([`EVENT_QUEUE`] events; when full, new events are dropped and counted) to the sampler, which
//! at every tick applies what arrived to a [`Mapper`] and sends the state. The sample's time is
//! the sampling instant on the clock of the event timestamps (CLOCK_REALTIME, ns since the UNIX
//! epoch), taken after the events were applied, so every event in a sample was stamped before
//! it; it is made strictly increasing should the system clock be stepped back.

use crate::clock::MonotonicClock;
use crate::parse::event::{DeviceEvent, Mapper, MouseMapper, Part, WiimoteMapper, system_ns};
use crate::send::outlet::{Outlet, PushError};
use crate::source::pace::{RateError, Ticker};
use crossbeam_channel::TryRecvError;
use evdev::{AbsoluteAxisCode, KeyCode, RelativeAxisCode};
use rhythm_wire::MAX_CHANNELS;
use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

/// Where Linux puts evdev device nodes.
pub const INPUT_DIR: &str = "/dev/input";
/// The name `hid-wiimote` gives a Wii Remote's IR camera device.
pub const WIIMOTE_IR_NAME: &str = "Nintendo Wii Remote IR";
/// The name `hid-wiimote` gives a Wii Remote's accelerometer device.
pub const WIIMOTE_ACCEL_NAME: &str = "Nintendo Wii Remote Accelerometer";
/// Default sampling rate of the device sources, Hz.
pub const DEFAULT_DEVICE_RATE: f64 = 100.0;
/// Capacity of the queue between a device's reader thread and the sampler, events.
pub const EVENT_QUEUE: usize = 4096;

/// How to get access to input devices; part of every permission message.
pub const PERMISSION_FIX: &str = "add your user to the `input` group (`sudo usermod -aG input \"$USER\"`, then log out and in again), \
or allow the device with a udev rule, e.g. in /etc/udev/rules.d/70-rhythm.rules \
`SUBSYSTEM==\"input\", KERNEL==\"event*\", ENV{ID_INPUT_MOUSE}==\"1\", MODE=\"0660\", GROUP=\"input\"` for mice or \
`SUBSYSTEM==\"input\", KERNEL==\"event*\", ATTRS{name}==\"Nintendo Wii Remote*\", MODE=\"0660\", GROUP=\"input\"` for Wii Remotes, \
then `sudo udevadm control --reload && sudo udevadm trigger`";

/// What a device can be used for, or why not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fit {
    /// Relative X and Y axes: `rhythm feed mouse`.
    Mouse,
    /// A Wii Remote's IR camera: `rhythm feed wiimote`.
    WiimoteIr,
    /// A Wii Remote's accelerometer: `rhythm feed wiimote`.
    WiimoteAccel,
    /// Not usable, and why.
    Unsuitable(&'static str),
}

impl fmt::Display for Fit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fit::Mouse => f.write_str("mouse (REL_X/REL_Y): `rhythm feed mouse`"),
            Fit::WiimoteIr => f.write_str("Wii Remote IR camera: `rhythm feed wiimote`"),
            Fit::WiimoteAccel => f.write_str("Wii Remote accelerometer: `rhythm feed wiimote`"),
            Fit::Unsuitable(why) => write!(f, "not usable: {why}"),
        }
    }
}

/// What matters about a device for classifying it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Capabilities {
    /// The device's name.
    pub name: String,
    /// Has `REL_X` and `REL_Y`.
    pub rel_xy: bool,
    /// Has `BTN_LEFT`.
    pub left_button: bool,
    /// Has `ABS_HAT0X` and `ABS_HAT0Y`.
    pub ir_axes: bool,
    /// Has `ABS_RX`, `ABS_RY`, `ABS_RZ` (or `ABS_X`, `ABS_Y`, `ABS_Z`).
    pub accel_axes: bool,
}

impl Capabilities {
    /// Reads them from an open device.
    pub fn of(device: &evdev::Device) -> Self {
        let rel = device.supported_relative_axes();
        let abs = device.supported_absolute_axes();
        let has_abs =
            |codes: &[AbsoluteAxisCode]| abs.is_some_and(|a| codes.iter().all(|&c| a.contains(c)));
        Self {
            name: device.name().unwrap_or("").to_string(),
            rel_xy: rel.is_some_and(|r| {
                r.contains(RelativeAxisCode::REL_X) && r.contains(RelativeAxisCode::REL_Y)
            }),
            left_button: device
                .supported_keys()
                .is_some_and(|k| k.contains(KeyCode::BTN_LEFT)),
            ir_axes: has_abs(&[AbsoluteAxisCode::ABS_HAT0X, AbsoluteAxisCode::ABS_HAT0Y]),
            accel_axes: has_abs(&[
                AbsoluteAxisCode::ABS_RX,
                AbsoluteAxisCode::ABS_RY,
                AbsoluteAxisCode::ABS_RZ,
            ]) || has_abs(&[
                AbsoluteAxisCode::ABS_X,
                AbsoluteAxisCode::ABS_Y,
                AbsoluteAxisCode::ABS_Z,
            ]),
        }
    }
}

/// What a device with these capabilities can be used for.
pub fn classify(c: &Capabilities) -> Fit {
    if c.name == WIIMOTE_IR_NAME {
        if c.ir_axes {
            Fit::WiimoteIr
        } else {
            Fit::Unsuitable("named like a Wii Remote IR device but without ABS_HAT0X/ABS_HAT0Y")
        }
    } else if c.name == WIIMOTE_ACCEL_NAME {
        if c.accel_axes {
            Fit::WiimoteAccel
        } else {
            Fit::Unsuitable("named like a Wii Remote accelerometer but without its three axes")
        }
    } else if c.rel_xy {
        Fit::Mouse
    } else if c.name.starts_with("Nintendo Wii Remote") {
        Fit::Unsuitable(
            "a Wii Remote's buttons or extension; `rhythm feed wiimote` reads its IR and accelerometer devices",
        )
    } else {
        Fit::Unsuitable("no REL_X/REL_Y axes, and not a Wii Remote IR or accelerometer device")
    }
}

/// Why a device cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DeviceError {
    /// There is no `/dev/input` at all.
    #[error(
        "{}: no such directory: this machine has no input devices (a virtual machine or a container?); \
`rhythm feed synth`, `csv` and `stdin` need none",
        dir.display()
    )]
    NoInputDir {
        /// The directory.
        dir: PathBuf,
    },
    /// The directory cannot be read.
    #[error("{}: {source}", dir.display())]
    ReadDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// No such device node.
    #[error("{}: no such device; `rhythm feed list` shows the input devices", path.display())]
    NotFound {
        /// The path.
        path: PathBuf,
    },
    /// Not allowed to open it.
    #[error("{}: permission denied; {PERMISSION_FIX}", path.display())]
    PermissionDenied {
        /// The path.
        path: PathBuf,
    },
    /// Opened, but it is not an evdev device.
    #[error("{}: not an evdev input device: {source}", path.display())]
    NotEvdev {
        /// The path.
        path: PathBuf,
        /// What the kernel said.
        source: io::Error,
    },
    /// An evdev device of the wrong kind.
    #[error("{} (\"{name}\") is not {wanted}: {fit}", path.display())]
    Unsuitable {
        /// The path.
        path: PathBuf,
        /// The device's name.
        name: String,
        /// What was needed.
        wanted: &'static str,
        /// What it is.
        fit: Fit,
    },
    /// The same Wii Remote part given twice.
    #[error("{} and {}: both are {what}; give one IR and one accelerometer device", first.display(), second.display())]
    Twice {
        /// The first.
        first: PathBuf,
        /// The second.
        second: PathBuf,
        /// The part.
        what: &'static str,
    },
    /// Nothing suitable found.
    #[error("{}/event*: none is {wanted}{}; `rhythm feed list` says why each device does not fit", dir.display(), summary(.seen))]
    NoneFound {
        /// What was looked for.
        wanted: &'static str,
        /// Where.
        dir: PathBuf,
        /// Devices seen, with what kept each from being used.
        seen: Vec<String>,
    },
    /// Reading failed while running.
    #[error("{}: reading failed (unplugged?): {source}", path.display())]
    Lost {
        /// The path.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// Grabbing the device failed.
    #[error("{}: cannot grab the device (another program holds it?): {source}", path.display())]
    Grab {
        /// The path.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

fn summary(seen: &[String]) -> String {
    if seen.is_empty() {
        " (there are no event devices)".into()
    } else {
        format!(" ({})", seen.join("; "))
    }
}

/// The error for an `open` of `path` that failed with `e`.
pub fn explain_open_error(path: &Path, e: io::Error) -> DeviceError {
    let path = path.to_path_buf();
    match e.kind() {
        io::ErrorKind::NotFound => DeviceError::NotFound { path },
        io::ErrorKind::PermissionDenied => DeviceError::PermissionDenied { path },
        _ => DeviceError::NotEvdev { path, source: e },
    }
}

/// Opens a device and reads its capabilities.
pub fn open(path: &Path) -> Result<(evdev::Device, Capabilities), DeviceError> {
    // Distinguish a missing node from one we may not open before evdev turns both into ioctl noise.
    std::fs::File::open(path).map_err(|e| explain_open_error(path, e))?;
    let device = evdev::Device::open(path).map_err(|e| explain_open_error(path, e))?;
    let caps = Capabilities::of(&device);
    Ok((device, caps))
}

/// One `/dev/input/event*` node and what it is.
#[derive(Debug)]
pub struct Candidate {
    /// The node.
    pub path: PathBuf,
    /// Its capabilities and fit, or why it could not be opened.
    pub probe: Result<(Capabilities, Fit), DeviceError>,
}

impl fmt::Display for Candidate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.probe {
            Ok((caps, fit)) => write!(f, "{}  \"{}\"  {fit}", self.path.display(), caps.name),
            Err(e) => write!(f, "{e}"),
        }
    }
}

/// The `event*` nodes of `dir` (normally [`INPUT_DIR`]) in numeric order, each probed.
pub fn list(dir: &Path) -> Result<Vec<Candidate>, DeviceError> {
    let entries = std::fs::read_dir(dir).map_err(|source| {
        if source.kind() == io::ErrorKind::NotFound {
            DeviceError::NoInputDir {
                dir: dir.to_path_buf(),
            }
        } else {
            DeviceError::ReadDir {
                dir: dir.to_path_buf(),
                source,
            }
        }
    })?;
    let mut nodes: Vec<(u64, PathBuf)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let n = name.strip_prefix("event")?.parse().ok()?;
            Some((n, e.path()))
        })
        .collect();
    nodes.sort();
    Ok(nodes
        .into_iter()
        .map(|(_, path)| {
            let probe = open(&path).map(|(_, caps)| {
                let fit = classify(&caps);
                (caps, fit)
            });
            Candidate { path, probe }
        })
        .collect())
}

/// An opened device for a source.
#[derive(Debug)]
pub struct OpenDevice {
    /// Which part of the source it is.
    pub part: Part,
    /// The node.
    pub path: PathBuf,
    /// Its name.
    pub name: String,
    device: evdev::Device,
}

fn part_of(fit: &Fit) -> Option<Part> {
    match fit {
        Fit::Mouse => Some(Part::Mouse),
        Fit::WiimoteIr => Some(Part::WiimoteIr),
        Fit::WiimoteAccel => Some(Part::WiimoteAccel),
        Fit::Unsuitable(_) => None,
    }
}

fn open_as(path: &Path, wanted: &'static str, accept: &[Part]) -> Result<OpenDevice, DeviceError> {
    let (device, caps) = open(path)?;
    let fit = classify(&caps);
    match part_of(&fit) {
        Some(part) if accept.contains(&part) => Ok(OpenDevice {
            part,
            path: path.to_path_buf(),
            name: caps.name,
            device,
        }),
        _ => Err(DeviceError::Unsuitable {
            path: path.to_path_buf(),
            name: caps.name,
            wanted,
            fit,
        }),
    }
}

/// Finds the first device of `dir` that is one of `accept`, noting why the others are not.
fn scan(dir: &Path, wanted: &'static str, accept: &[Part]) -> Result<Vec<OpenDevice>, DeviceError> {
    let mut found: Vec<OpenDevice> = Vec::new();
    let mut seen = Vec::new();
    for c in list(dir)? {
        match c.probe {
            Ok((caps, fit)) => match part_of(&fit) {
                Some(part) if accept.contains(&part) && !found.iter().any(|d| d.part == part) => {
                    // Reopen: listing closed it.
                    found.push(open_as(&c.path, wanted, accept)?);
                }
                Some(part) if accept.contains(&part) => {}
                _ => seen.push(format!("{} \"{}\": {fit}", c.path.display(), caps.name)),
            },
            Err(DeviceError::PermissionDenied { path }) => {
                seen.push(format!("{}: permission denied", path.display()))
            }
            Err(e) => seen.push(e.to_string()),
        }
    }
    if found.is_empty() {
        let denied = seen.iter().any(|s| s.ends_with("permission denied"));
        if denied {
            seen.push(format!("to read them, {PERMISSION_FIX}"));
        }
        return Err(DeviceError::NoneFound {
            wanted,
            dir: dir.to_path_buf(),
            seen,
        });
    }
    Ok(found)
}

/// The mouse at `path`, or the first mouse in `dir`.
pub fn find_mouse(path: Option<&Path>, dir: &Path) -> Result<OpenDevice, DeviceError> {
    const WANTED: &str = "a mouse (a device with REL_X and REL_Y)";
    match path {
        Some(p) => open_as(p, WANTED, &[Part::Mouse]),
        None => Ok(scan(dir, WANTED, &[Part::Mouse])?.remove(0)),
    }
}

/// The Wii Remote's IR and accelerometer devices at `paths` (one or both), or the first of each
/// in `dir`. A remote with only one of them is used with the other's channels invalid.
pub fn find_wiimote(paths: &[PathBuf], dir: &Path) -> Result<Vec<OpenDevice>, DeviceError> {
    const WANTED: &str = "a Wii Remote IR or accelerometer device (the hid-wiimote driver)";
    let accept = [Part::WiimoteIr, Part::WiimoteAccel];
    if paths.is_empty() {
        return scan(dir, WANTED, &accept);
    }
    let mut found: Vec<OpenDevice> = Vec::new();
    for p in paths {
        let d = open_as(p, WANTED, &accept)?;
        if let Some(other) = found.iter().find(|o| o.part == d.part) {
            return Err(DeviceError::Twice {
                first: other.path.clone(),
                second: d.path,
                what: if d.part == Part::WiimoteIr {
                    "IR camera devices"
                } else {
                    "accelerometer devices"
                },
            });
        }
        found.push(d);
    }
    Ok(found)
}

/// Why a device source stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A device failed.
    #[error(transparent)]
    Device(#[from] DeviceError),
    /// The rate is invalid.
    #[error(transparent)]
    Rate(#[from] RateError),
    /// The sample could not be queued.
    #[error(transparent)]
    Push(#[from] PushError),
    /// A reader thread could not be started.
    #[error("cannot start a device reader thread: {0}")]
    Thread(io::Error),
}

/// Sends the mouse's integrated position at `rate` Hz until the outlet says stop; with `grab`
/// the device is taken exclusively (the desktop pointer stops moving with it).
pub fn run_mouse(
    mut device: OpenDevice,
    rate: f64,
    buttons: bool,
    grab: bool,
    out: &mut Outlet<'_>,
) -> Result<(), RunError> {
    if grab {
        device.device.grab().map_err(|source| DeviceError::Grab {
            path: device.path.clone(),
            source,
        })?;
    }
    run_sampled(MouseMapper::new(buttons), vec![device], rate, out)
}

/// Sends the Wii Remote's six channels ([`WiimoteMapper`]) at `rate` Hz until the outlet says
/// stop.
pub fn run_wiimote(
    devices: Vec<OpenDevice>,
    rate: f64,
    out: &mut Outlet<'_>,
) -> Result<(), RunError> {
    run_sampled(WiimoteMapper::new(), devices, rate, out)
}

enum Message {
    Event(Part, DeviceEvent),
    Lost(PathBuf, io::Error),
}

fn run_sampled<M: Mapper>(
    mut mapper: M,
    devices: Vec<OpenDevice>,
    rate: f64,
    out: &mut Outlet<'_>,
) -> Result<(), RunError> {
    let clock = MonotonicClock::new();
    let mut ticker = Ticker::new(rate, crate::clock::Clock::now(&clock))?;
    let (tx, rx) = crossbeam_channel::bounded(EVENT_QUEUE);
    let lost = Arc::new(AtomicU64::new(0));
    for OpenDevice {
        part,
        path,
        mut device,
        ..
    } in devices
    {
        let (tx, lost) = (tx.clone(), lost.clone());
        // The reader blocks in read(2); when the sampler is gone it ends at its next event.
        std::thread::Builder::new()
            .name(format!("feed-{}", path.display()))
            .spawn(move || {
                loop {
                    match device.fetch_events() {
                        Ok(events) => {
                            for e in events {
                                match tx.try_send(Message::Event(part, DeviceEvent::from(e))) {
                                    Ok(()) => {}
                                    Err(crossbeam_channel::TrySendError::Full(_)) => {
                                        lost.fetch_add(1, Ordering::Relaxed);
                                    }
                                    Err(crossbeam_channel::TrySendError::Disconnected(_)) => return,
                                }
                            }
                        }
                        Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                        Err(e) => {
                            let _ = tx.send(Message::Lost(path, e));
                            return;
                        }
                    }
                }
            })
            .map_err(RunError::Thread)?;
    }
    drop(tx);
    let mut values = [0.0; MAX_CHANNELS];
    let mut last_ns = 0u64;
    while !out.stopped() {
        let tick = ticker.wait(&clock);
        out.counters().skipped_ticks(tick.skipped);
        loop {
            match rx.try_recv() {
                Ok(Message::Event(part, e)) => mapper.apply(part, &e),
                Ok(Message::Lost(path, source)) => {
                    return Err(DeviceError::Lost { path, source }.into());
                }
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => break,
            }
        }
        out.counters()
            .events_dropped(lost.swap(0, Ordering::Relaxed));
        let time_ns = system_ns(SystemTime::now()).max(last_ns + 1);
        last_ns = time_ns;
        let n = mapper.channels();
        let mask = mapper.read(&mut values[..n]);
        out.push(time_ns, &values[..n], mask)?;
    }
    Ok(())
}
