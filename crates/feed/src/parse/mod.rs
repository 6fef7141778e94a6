//! Parsing, pure and without I/O: [`mod@line`] turns one `stdin` line into values, [`event`] turns
//! evdev events into mouse and Wii Remote samples.

pub mod event;
pub mod line;
