//! The evdev-event-to-sample mappings on synthetic event sequences: no device needed.

use evdev::{AbsoluteAxisCode as Abs, KeyCode, RelativeAxisCode as Rel};
use rhythm_feed::parse::event::{DeviceEvent as E, Mapper, MouseMapper, Part, WiimoteMapper};

fn read(m: &impl Mapper) -> (Vec<f64>, u8) {
    let mut out = [f64::NAN; 8];
    let mask = m.read(&mut out);
    (out[..m.channels()].to_vec(), mask)
}

fn feed(m: &mut impl Mapper, part: Part, events: &[E]) {
    for e in events {
        m.apply(part, e);
    }
}

#[test]
fn mouse_motion_is_integrated_frame_by_frame() {
    let mut m = MouseMapper::new(false);
    assert_eq!(
        read(&m),
        (vec![0.0, 0.0], 0b11),
        "the position starts at the origin"
    );
    feed(
        &mut m,
        Part::Mouse,
        &[
            E::rel(1, Rel::REL_X, 5),
            E::rel(1, Rel::REL_Y, -3),
            E::report(1),
            E::rel(2, Rel::REL_X, 2),
            E::report(2),
            E::rel(3, Rel::REL_Y, 10),
            E::rel(3, Rel::REL_Y, 1), // two events of one axis in a frame add up
            E::rel(3, Rel::REL_WHEEL, 7), // the wheel is not a channel
            E::report(3),
        ],
    );
    assert_eq!(read(&m), (vec![7.0, 8.0], 0b11));
    assert_eq!(m.frames(), 3);
}

#[test]
fn a_half_frame_is_not_seen_until_its_report() {
    let mut m = MouseMapper::new(false);
    feed(
        &mut m,
        Part::Mouse,
        &[
            E::rel(1, Rel::REL_X, 4),
            E::report(1),
            E::rel(2, Rel::REL_X, 100),
        ],
    );
    assert_eq!(m.position(), [4, 0]);
    m.apply(Part::Mouse, &E::rel(2, Rel::REL_Y, -100));
    assert_eq!(m.position(), [4, 0]);
    m.apply(Part::Mouse, &E::report(2));
    assert_eq!(m.position(), [104, -100]);
}

#[test]
fn after_syn_dropped_events_are_discarded_up_to_the_next_report() {
    let mut m = MouseMapper::new(true);
    feed(
        &mut m,
        Part::Mouse,
        &[
            E::rel(1, Rel::REL_X, 10),
            E::key(1, KeyCode::BTN_LEFT, 1),
            E::report(1),
            E::rel(2, Rel::REL_X, 3), // a frame the kernel cut short
            E::dropped(2),
            E::rel(3, Rel::REL_X, 50), // still in the broken stretch
            E::key(3, KeyCode::BTN_LEFT, 0),
            E::report(3),
            E::rel(4, Rel::REL_X, 1),
            E::report(4),
        ],
    );
    assert_eq!(m.position(), [11, 0]);
    assert_eq!(m.buttons(), 1, "the release was in the discarded stretch");
    assert_eq!((m.frames(), m.resyncs()), (2, 1));
}

#[test]
fn mouse_buttons_are_an_optional_third_channel() {
    let mut m = MouseMapper::new(true);
    feed(
        &mut m,
        Part::Mouse,
        &[
            E::key(1, KeyCode::BTN_LEFT, 1),
            E::key(1, KeyCode::BTN_MIDDLE, 1),
            E::report(1),
        ],
    );
    assert_eq!(read(&m), (vec![0.0, 0.0, 5.0], 0b111));
    feed(
        &mut m,
        Part::Mouse,
        &[
            E::key(2, KeyCode::BTN_LEFT, 0),
            E::key(2, KeyCode::BTN_RIGHT, 1),
            E::key(2, KeyCode::BTN_RIGHT, 2), // auto-repeat changes nothing
            E::key(2, KeyCode::KEY_A, 1),     // not a mouse button
            E::report(2),
        ],
    );
    assert_eq!(read(&m).0[2], 6.0);
    assert_eq!(MouseMapper::new(false).channels(), 2);
}

#[test]
fn events_of_other_parts_do_not_move_the_mouse() {
    let mut m = MouseMapper::new(false);
    feed(
        &mut m,
        Part::WiimoteAccel,
        &[E::rel(1, Rel::REL_X, 5), E::report(1)],
    );
    assert_eq!(m.position(), [0, 0]);
}

#[test]
fn evdev_input_events_convert_with_their_fields() {
    let raw = evdev::InputEvent::new(evdev::EventType::RELATIVE.0, Rel::REL_Y.0, -9);
    let e = E::from(raw);
    assert_eq!(
        e,
        E::rel(0, Rel::REL_Y, -9),
        "InputEvent::new stamps the epoch"
    );
    let now = evdev::InputEvent::new_now(evdev::EventType::RELATIVE.0, Rel::REL_X.0, 1);
    let e = E::from(now);
    let wall = rhythm_feed::parse::event::system_ns(std::time::SystemTime::now());
    assert!(
        e.time_ns <= wall && wall - e.time_ns < 60_000_000_000,
        "{} vs {wall}",
        e.time_ns
    );
}

/// One IR frame as hid-wiimote reports it: four points, then SYN_REPORT.
fn ir_frame(t: u64, points: [(i32, i32); 4]) -> Vec<E> {
    let hats = [
        (Abs::ABS_HAT0X, Abs::ABS_HAT0Y),
        (Abs::ABS_HAT1X, Abs::ABS_HAT1Y),
        (Abs::ABS_HAT2X, Abs::ABS_HAT2Y),
        (Abs::ABS_HAT3X, Abs::ABS_HAT3Y),
    ];
    let mut v: Vec<E> = hats
        .iter()
        .zip(points)
        .flat_map(|(&(hx, hy), (x, y))| [E::abs(t, hx, x), E::abs(t, hy, y)])
        .collect();
    v.push(E::report(t));
    v
}

const UNSEEN: (i32, i32) = (1023, 1023);

#[test]
fn wiimote_channels_start_invalid() {
    let m = WiimoteMapper::new();
    assert_eq!(read(&m), (vec![0.0; 6], 0));
}

#[test]
fn wiimote_ir_points_map_to_channels_and_unseen_points_are_invalid() {
    let mut m = WiimoteMapper::new();
    feed(
        &mut m,
        Part::WiimoteIr,
        &ir_frame(1, [(400, 300), (520, 305), UNSEEN, UNSEEN]),
    );
    let (values, mask) = read(&m);
    assert_eq!(
        mask, 0b10_0011,
        "point 0 and the spread; no accelerometer yet"
    );
    assert_eq!(&values[..2], &[400.0, 300.0]);
    assert!((values[5] - 120.0f64.hypot(5.0)).abs() < 1e-12);
    // Point 1 leaves the camera's view: the spread goes invalid, point 0 stays.
    feed(
        &mut m,
        Part::WiimoteIr,
        &ir_frame(2, [(401, 299), UNSEEN, UNSEEN, UNSEEN]),
    );
    assert_eq!(read(&m), (vec![401.0, 299.0, 0.0, 0.0, 0.0, 0.0], 0b11));
    // Both gone.
    feed(&mut m, Part::WiimoteIr, &ir_frame(3, [UNSEEN; 4]));
    assert_eq!(read(&m).1, 0);
    assert_eq!(m.ir_point(0), None);
}

#[test]
fn wiimote_axes_the_kernel_does_not_repeat_keep_their_value() {
    // The input core sends only axes that changed: a frame with just HAT0X moves x alone.
    let mut m = WiimoteMapper::new();
    feed(
        &mut m,
        Part::WiimoteIr,
        &ir_frame(1, [(100, 200), UNSEEN, UNSEEN, UNSEEN]),
    );
    feed(
        &mut m,
        Part::WiimoteIr,
        &[E::abs(2, Abs::ABS_HAT0X, 110), E::report(2)],
    );
    assert_eq!(m.ir_point(0), Some((110, 200)));
}

#[test]
fn wiimote_accelerometer_fills_channels_2_to_4() {
    let mut m = WiimoteMapper::new();
    feed(
        &mut m,
        Part::WiimoteAccel,
        &[
            E::abs(1, Abs::ABS_RX, -12),
            E::abs(1, Abs::ABS_RY, 3),
            E::abs(1, Abs::ABS_RZ, 101),
            E::report(1),
        ],
    );
    assert_eq!(read(&m), (vec![0.0, 0.0, -12.0, 3.0, 101.0, 0.0], 0b1_1100));
    // hid-wiimote-plus reports the same axes as ABS_X/Y/Z.
    feed(
        &mut m,
        Part::WiimoteAccel,
        &[E::abs(2, Abs::ABS_X, 7), E::report(2)],
    );
    assert_eq!(m.accel(), [Some(7), Some(3), Some(101)]);
}

#[test]
fn wiimote_devices_interleave_without_committing_each_others_frames() {
    // Two reader threads: an accelerometer SYN_REPORT in the middle of an IR frame must not
    // commit the half IR frame.
    let mut m = WiimoteMapper::new();
    m.apply(Part::WiimoteIr, &E::abs(1, Abs::ABS_HAT0X, 500));
    feed(
        &mut m,
        Part::WiimoteAccel,
        &[E::abs(1, Abs::ABS_RX, 1), E::report(1)],
    );
    assert_eq!(m.ir_point(0), None);
    assert_eq!(m.accel(), [Some(1), None, None]);
    feed(
        &mut m,
        Part::WiimoteIr,
        &[E::abs(1, Abs::ABS_HAT0Y, 600), E::report(1)],
    );
    assert_eq!(m.ir_point(0), Some((500, 600)));
    assert_eq!(m.frames(), (1, 1));
    // Channels 2..5 of a part with a missing axis: only the axes it has are valid.
    assert_eq!(read(&m).1, 0b0111);
}

#[test]
fn wiimote_syn_dropped_discards_the_broken_frame() {
    let mut m = WiimoteMapper::new();
    feed(
        &mut m,
        Part::WiimoteIr,
        &ir_frame(1, [(10, 20), UNSEEN, UNSEEN, UNSEEN]),
    );
    feed(
        &mut m,
        Part::WiimoteIr,
        &[
            E::abs(2, Abs::ABS_HAT0X, 900),
            E::dropped(2),
            E::abs(3, Abs::ABS_HAT0Y, 700),
            E::report(3),
        ],
    );
    assert_eq!(m.ir_point(0), Some((10, 20)));
    feed(
        &mut m,
        Part::WiimoteIr,
        &[E::abs(4, Abs::ABS_HAT0Y, 21), E::report(4)],
    );
    assert_eq!(m.ir_point(0), Some((10, 21)), "the discarded x never lands");
}

#[test]
fn mouse_events_do_not_reach_the_wiimote() {
    let mut m = WiimoteMapper::new();
    feed(
        &mut m,
        Part::Mouse,
        &ir_frame(1, [(1, 2), (3, 4), UNSEEN, UNSEEN]),
    );
    assert_eq!(read(&m).1, 0);
}
