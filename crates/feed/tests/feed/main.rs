//! Integration tests of rhythm-feed: sources end to end into a real UDP socket on loopback, the
//! evdev mappings on synthetic event sequences, and the device listing on a fake /dev/input.

mod csv_udp;
mod devices;
mod mapping;
mod sending;
mod stdin_udp;
mod support;
mod synth_csv;
