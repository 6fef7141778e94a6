//! Finding devices and explaining failures, on fake /dev/input directories (this machine may
//! have none at all).

use rhythm_feed::source::evdev::{
    Capabilities, DeviceError, Fit, WIIMOTE_ACCEL_NAME, WIIMOTE_IR_NAME, classify,
    explain_open_error, find_mouse, find_wiimote, list,
};
use std::io;
use std::path::{Path, PathBuf};

fn caps(name: &str) -> Capabilities {
    Capabilities {
        name: name.into(),
        rel_xy: false,
        left_button: false,
        ir_axes: false,
        accel_axes: false,
    }
}

#[test]
fn devices_are_classified_by_axes_and_wiimote_names() {
    let mouse = Capabilities {
        rel_xy: true,
        left_button: true,
        ..caps("Logitech USB Optical Mouse")
    };
    assert_eq!(classify(&mouse), Fit::Mouse);
    let ir = Capabilities {
        ir_axes: true,
        ..caps(WIIMOTE_IR_NAME)
    };
    assert_eq!(classify(&ir), Fit::WiimoteIr);
    let accel = Capabilities {
        accel_axes: true,
        ..caps(WIIMOTE_ACCEL_NAME)
    };
    assert_eq!(classify(&accel), Fit::WiimoteAccel);
    for unsuitable in [
        caps("AT Translated Set 2 keyboard"),
        caps(WIIMOTE_IR_NAME),
        caps("Nintendo Wii Remote"),
        Capabilities {
            accel_axes: true,
            ..caps("Some joystick")
        },
    ] {
        assert!(
            matches!(classify(&unsuitable), Fit::Unsuitable(_)),
            "{unsuitable:?}"
        );
    }
    assert!(
        classify(&caps("Nintendo Wii Remote"))
            .to_string()
            .contains("feed wiimote")
    );
}

#[test]
fn a_machine_without_dev_input_is_told_so() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("input");
    let e = list(&missing).unwrap_err();
    assert!(matches!(e, DeviceError::NoInputDir { .. }));
    let text = e.to_string();
    assert!(
        text.contains(&missing.display().to_string()) && text.contains("no input devices"),
        "{text}"
    );
    // The sources say the same.
    assert!(
        find_mouse(None, &missing)
            .unwrap_err()
            .to_string()
            .contains("no input devices")
    );
}

#[test]
fn event_nodes_are_listed_in_numeric_order_and_non_devices_explained() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["event10", "event2", "mouse0", "by-id", "eventX"] {
        std::fs::write(dir.path().join(name), b"").unwrap();
    }
    let found = list(dir.path()).unwrap();
    let paths: Vec<PathBuf> = found.iter().map(|c| c.path.clone()).collect();
    assert_eq!(
        paths,
        vec![dir.path().join("event2"), dir.path().join("event10")]
    );
    for c in &found {
        let e = c.probe.as_ref().unwrap_err();
        assert!(matches!(e, DeviceError::NotEvdev { .. }), "{e}");
        assert!(c.to_string().contains("not an evdev input device"), "{c}");
    }
    // Nothing to use: the message lists what was seen and points at `feed list`.
    let e = find_wiimote(&[], dir.path()).unwrap_err().to_string();
    assert!(
        e.contains("/event*: none is a Wii Remote IR or accelerometer device"),
        "{e}"
    );
    assert!(
        e.contains("event2") && e.contains("rhythm feed list"),
        "{e}"
    );
}

#[test]
fn an_empty_input_directory_says_there_are_no_devices() {
    let dir = tempfile::tempdir().unwrap();
    assert!(list(dir.path()).unwrap().is_empty());
    let e = find_mouse(None, dir.path()).unwrap_err().to_string();
    assert!(e.contains("there are no event devices"), "{e}");
}

#[test]
fn a_missing_device_names_the_path_and_the_way_to_look() {
    let path = Path::new("/nonexistent/rhythm-test/event0");
    let e = find_mouse(Some(path), Path::new("/dev/input")).unwrap_err();
    assert!(matches!(e, DeviceError::NotFound { .. }));
    let text = e.to_string();
    assert!(
        text.starts_with("/nonexistent/rhythm-test/event0: no such device"),
        "{text}"
    );
    assert!(text.contains("rhythm feed list"), "{text}");
}

#[test]
fn a_permission_problem_names_the_path_and_the_fix() {
    // Root may open anything, so the mapping is tested on the error itself.
    let e = explain_open_error(
        Path::new("/dev/input/event7"),
        io::Error::from(io::ErrorKind::PermissionDenied),
    );
    let text = e.to_string();
    assert!(
        text.starts_with("/dev/input/event7: permission denied"),
        "{text}"
    );
    assert!(
        text.contains("`input` group") && text.contains("udev rule"),
        "{text}"
    );
}
