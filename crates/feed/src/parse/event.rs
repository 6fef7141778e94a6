//! From evdev events to samples, for the mouse and the Wii Remote: pure state machines fed one
//! event at a time (no device needed), read at each sampling instant.
//!
//! Events come in frames closed by `SYN_REPORT`; a frame takes effect only when it is complete,
//! so a sample never holds half of one (an X without its Y). After `SYN_DROPPED` (the kernel's
//! buffer overflowed) the events up to and including the next `SYN_REPORT` are discarded, as
//! the evdev documentation prescribes.
//!
//! * [`MouseMapper`]: `REL_X`/`REL_Y` integrated into a position in counts (≈ pixels without
//!   pointer acceleration), x right and y down, from (0, 0) when the feed starts; optionally a
//!   third channel with the buttons (left 1 + right 2 + middle 4).
//! * [`WiimoteMapper`]: the `hid-wiimote` driver's "Nintendo Wii Remote IR" device (`ABS_HAT0X`
//!   … `ABS_HAT3Y`: up to four IR points, x 0–1023, y 0–767 camera pixels; a point the camera
//!   does not see reads 1023, 1023) and its "Nintendo Wii Remote Accelerometer" device
//!   (`ABS_RX`, `ABS_RY`, `ABS_RZ`, raw counts about 0x200 removed, roughly ±500, about 100 per g,
//!   uncalibrated; `ABS_X`/`ABS_Y`/`ABS_Z` as the out-of-tree hid-wiimote-plus reports them are
//!   read the same). Six channels, see [`WiimoteMapper`].

use evdev::{AbsoluteAxisCode, EventType, KeyCode, RelativeAxisCode, SynchronizationCode};
use std::time::{SystemTime, UNIX_EPOCH};

/// One evdev event, with its timestamp in nanoseconds since the UNIX epoch (the kernel stamps
/// evdev events with CLOCK_REALTIME unless told otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceEvent {
    /// The kernel's timestamp, ns since the UNIX epoch.
    pub time_ns: u64,
    /// The event type (`EV_REL`, `EV_ABS`, …).
    pub kind: EventType,
    /// The code within the type (`REL_X`, …).
    pub code: u16,
    /// The value.
    pub value: i32,
}

impl DeviceEvent {
    /// A relative-axis event.
    pub fn rel(time_ns: u64, axis: RelativeAxisCode, value: i32) -> Self {
        Self::new(time_ns, EventType::RELATIVE, axis.0, value)
    }

    /// An absolute-axis event.
    pub fn abs(time_ns: u64, axis: AbsoluteAxisCode, value: i32) -> Self {
        Self::new(time_ns, EventType::ABSOLUTE, axis.0, value)
    }

    /// A key or button event: 1 pressed, 0 released, 2 auto-repeat.
    pub fn key(time_ns: u64, key: KeyCode, value: i32) -> Self {
        Self::new(time_ns, EventType::KEY, key.0, value)
    }

    /// `SYN_REPORT`: the end of a frame.
    pub fn report(time_ns: u64) -> Self {
        Self::new(
            time_ns,
            EventType::SYNCHRONIZATION,
            SynchronizationCode::SYN_REPORT.0,
            0,
        )
    }

    /// `SYN_DROPPED`: the kernel lost events.
    pub fn dropped(time_ns: u64) -> Self {
        Self::new(
            time_ns,
            EventType::SYNCHRONIZATION,
            SynchronizationCode::SYN_DROPPED.0,
            0,
        )
    }

    /// Any event.
    pub fn new(time_ns: u64, kind: EventType, code: u16, value: i32) -> Self {
        Self {
            time_ns,
            kind,
            code,
            value,
        }
    }

    fn is(&self, kind: EventType, code: u16) -> bool {
        self.kind == kind && self.code == code
    }
}

impl From<evdev::InputEvent> for DeviceEvent {
    fn from(e: evdev::InputEvent) -> Self {
        Self::new(
            system_ns(e.timestamp()),
            e.event_type(),
            e.code(),
            e.value(),
        )
    }
}

/// A system time in ns since the UNIX epoch; 0 before it.
pub fn system_ns(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

/// Which of a source's evdev devices an event came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// A mouse.
    Mouse,
    /// The Wii Remote's IR camera device.
    WiimoteIr,
    /// The Wii Remote's accelerometer device.
    WiimoteAccel,
}

/// A device state that events update and a sampler reads.
pub trait Mapper {
    /// Channels of every sample.
    fn channels(&self) -> usize;

    /// Applies one event from `part`.
    fn apply(&mut self, part: Part, event: &DeviceEvent);

    /// Writes the current values into `out[..channels()]` and returns the valid mask.
    fn read(&self, out: &mut [f64]) -> u8;
}

/// Frame bookkeeping: a frame commits at `SYN_REPORT`, and `SYN_DROPPED` discards up to the
/// next one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Frames {
    discarding: bool,
    committed: u64,
    resyncs: u64,
}

/// What a `SYN` event means for the frame.
enum Syn {
    Commit,
    Discard,
    Other,
}

impl Frames {
    /// Classifies a synchronisation event; `None` if `e` is not one.
    fn sync(&mut self, e: &DeviceEvent) -> Option<Syn> {
        if e.kind != EventType::SYNCHRONIZATION {
            return None;
        }
        Some(if e.code == SynchronizationCode::SYN_DROPPED.0 {
            self.discarding = true;
            self.resyncs += 1;
            Syn::Discard
        } else if e.code == SynchronizationCode::SYN_REPORT.0 {
            if std::mem::take(&mut self.discarding) {
                Syn::Discard
            } else {
                self.committed += 1;
                Syn::Commit
            }
        } else {
            Syn::Other
        })
    }
}

/// Mouse buttons in the optional buttons channel, with their bit values.
pub const MOUSE_BUTTONS: [(KeyCode, u8); 3] = [
    (KeyCode::BTN_LEFT, 1),
    (KeyCode::BTN_RIGHT, 2),
    (KeyCode::BTN_MIDDLE, 4),
];

/// A mouse: relative motion integrated into a position.
///
/// Channels: 0 x, 1 y (counts, x right, y down, (0, 0) at the start), and with buttons 2: the
/// buttons held (left 1 + right 2 + middle 4). Every channel is always valid.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MouseMapper {
    buttons_channel: bool,
    position: [i64; 2],
    motion: [i64; 2],
    buttons: u8,
    pending_buttons: u8,
    frames: Frames,
}

impl MouseMapper {
    /// A mouse at (0, 0), with the buttons channel if `buttons`.
    pub fn new(buttons: bool) -> Self {
        Self {
            buttons_channel: buttons,
            ..Self::default()
        }
    }

    /// The integrated position, counts.
    pub fn position(&self) -> [i64; 2] {
        self.position
    }

    /// The buttons held (left 1 + right 2 + middle 4).
    pub fn buttons(&self) -> u8 {
        self.buttons
    }

    /// Complete frames applied.
    pub fn frames(&self) -> u64 {
        self.frames.committed
    }

    /// `SYN_DROPPED`s seen (each loses the motion of the dropped events).
    pub fn resyncs(&self) -> u64 {
        self.frames.resyncs
    }
}

impl Mapper for MouseMapper {
    fn channels(&self) -> usize {
        if self.buttons_channel { 3 } else { 2 }
    }

    fn apply(&mut self, part: Part, e: &DeviceEvent) {
        if part != Part::Mouse {
            return;
        }
        match self.frames.sync(e) {
            Some(Syn::Commit) => {
                self.position[0] += self.motion[0];
                self.position[1] += self.motion[1];
                self.buttons = self.pending_buttons;
                self.motion = [0, 0];
                return;
            }
            Some(Syn::Discard) => {
                self.motion = [0, 0];
                self.pending_buttons = self.buttons;
                return;
            }
            Some(Syn::Other) => return,
            None if self.frames.discarding => return,
            None => {}
        }
        if e.is(EventType::RELATIVE, RelativeAxisCode::REL_X.0) {
            self.motion[0] += i64::from(e.value);
        } else if e.is(EventType::RELATIVE, RelativeAxisCode::REL_Y.0) {
            self.motion[1] += i64::from(e.value);
        } else if e.kind == EventType::KEY
            && let Some(&(_, bit)) = MOUSE_BUTTONS.iter().find(|(k, _)| k.0 == e.code)
        {
            match e.value {
                0 => self.pending_buttons &= !bit,
                1 => self.pending_buttons |= bit,
                _ => {}
            }
        }
    }

    fn read(&self, out: &mut [f64]) -> u8 {
        out[0] = self.position[0] as f64;
        out[1] = self.position[1] as f64;
        if self.buttons_channel {
            out[2] = f64::from(self.buttons);
            0b111
        } else {
            0b11
        }
    }
}

/// The IR camera's largest x, pixels.
pub const IR_MAX_X: i32 = 1023;
/// The IR camera's largest y, pixels; a larger y (the driver reports 1023) means "not seen".
pub const IR_MAX_Y: i32 = 767;

/// Names of the Wii Remote channels, in order.
pub const WIIMOTE_CHANNELS: [&str; 6] =
    ["ir_x", "ir_y", "accel_x", "accel_y", "accel_z", "ir_spread"];

/// A Wii Remote through `hid-wiimote`: its IR and accelerometer devices, merged.
///
/// Channels (each valid only while it has a reading):
///
/// | # | name | units | from |
/// |---|---|---|---|
/// | 0 | `ir_x` | camera px, 0–1023 | IR point 0, `ABS_HAT0X`; valid while the camera sees it |
/// | 1 | `ir_y` | camera px, 0–767 | IR point 0, `ABS_HAT0Y` |
/// | 2 | `accel_x` | raw counts, ≈ ±500 | `ABS_RX` |
/// | 3 | `accel_y` | raw counts | `ABS_RY` |
/// | 4 | `accel_z` | raw counts | `ABS_RZ` |
/// | 5 | `ir_spread` | camera px | distance between IR points 0 and 1 (the sensor bar's two ends): grows as the remote nears the bar; valid while both are seen |
///
/// Before a device's first complete frame its channels are invalid.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WiimoteMapper {
    ir: [Option<i32>; 8],
    ir_pending: [Option<i32>; 8],
    ir_frames: Frames,
    accel: [Option<i32>; 3],
    accel_pending: [Option<i32>; 3],
    accel_frames: Frames,
}

impl WiimoteMapper {
    /// A remote with no readings yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// IR point `i` (0–3) if the camera sees it: (x, y) camera pixels.
    pub fn ir_point(&self, i: usize) -> Option<(i32, i32)> {
        match (self.ir[2 * i], self.ir[2 * i + 1]) {
            (Some(x), Some(y)) if (0..=IR_MAX_X).contains(&x) && (0..=IR_MAX_Y).contains(&y) => {
                Some((x, y))
            }
            _ => None,
        }
    }

    /// The accelerometer's last complete reading.
    pub fn accel(&self) -> [Option<i32>; 3] {
        self.accel
    }

    /// Complete frames applied: (IR, accelerometer).
    pub fn frames(&self) -> (u64, u64) {
        (self.ir_frames.committed, self.accel_frames.committed)
    }
}

/// The accelerometer axis of an absolute code: RX/RY/RZ (hid-wiimote) or X/Y/Z (hid-wiimote-plus).
fn accel_axis(code: u16) -> Option<usize> {
    let c = AbsoluteAxisCode(code);
    [
        (AbsoluteAxisCode::ABS_RX, AbsoluteAxisCode::ABS_X),
        (AbsoluteAxisCode::ABS_RY, AbsoluteAxisCode::ABS_Y),
        (AbsoluteAxisCode::ABS_RZ, AbsoluteAxisCode::ABS_Z),
    ]
    .iter()
    .position(|&(r, p)| c == r || c == p)
}

/// Applies one event to a committed/pending pair of axis arrays.
fn apply_axes<const N: usize>(
    frames: &mut Frames,
    committed: &mut [Option<i32>; N],
    pending: &mut [Option<i32>; N],
    e: &DeviceEvent,
    axis: impl Fn(u16) -> Option<usize>,
) {
    match frames.sync(e) {
        Some(Syn::Commit) => *committed = *pending,
        Some(Syn::Discard) => *pending = *committed,
        Some(Syn::Other) => {}
        None if frames.discarding => {}
        None => {
            if e.kind == EventType::ABSOLUTE
                && let Some(i) = axis(e.code)
            {
                pending[i] = Some(e.value);
            }
        }
    }
}

impl Mapper for WiimoteMapper {
    fn channels(&self) -> usize {
        WIIMOTE_CHANNELS.len()
    }

    fn apply(&mut self, part: Part, e: &DeviceEvent) {
        match part {
            Part::WiimoteIr => {
                let hat0 = AbsoluteAxisCode::ABS_HAT0X.0;
                apply_axes(
                    &mut self.ir_frames,
                    &mut self.ir,
                    &mut self.ir_pending,
                    e,
                    |code| {
                        (hat0..hat0 + 8)
                            .contains(&code)
                            .then(|| usize::from(code - hat0))
                    },
                );
            }
            Part::WiimoteAccel => apply_axes(
                &mut self.accel_frames,
                &mut self.accel,
                &mut self.accel_pending,
                e,
                accel_axis,
            ),
            Part::Mouse => {}
        }
    }

    fn read(&self, out: &mut [f64]) -> u8 {
        out[..6].fill(0.0);
        let mut mask = 0u8;
        let p0 = self.ir_point(0);
        if let Some((x, y)) = p0 {
            out[0] = f64::from(x);
            out[1] = f64::from(y);
            mask |= 0b11;
        }
        for (i, a) in self.accel.iter().enumerate() {
            if let Some(v) = a {
                out[2 + i] = f64::from(*v);
                mask |= 1 << (2 + i);
            }
        }
        if let (Some((x0, y0)), Some((x1, y1))) = (p0, self.ir_point(1)) {
            out[5] = f64::from(x1 - x0).hypot(f64::from(y1 - y0));
            mask |= 1 << 5;
        }
        mask
    }
}
