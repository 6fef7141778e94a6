//! Integration tests of rhythm-feed: sources end to end into a real UDP socket on loopback, the
//! evdev mappings on synthetic event sequences, and the device listing on a fake /dev/input.

mod devices;
mod learned;
mod lines_udp;
mod mapping;
mod recognition;
mod replay_udp;
mod sending;
mod support;
mod survey;
mod synth_csv;
