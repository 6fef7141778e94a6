//! The sources, one per `rhythm feed` subcommand: [`stdin`], [`csv`], [`synth`], and [`evdev`]
//! (`mouse`, `wiimote`, `list`); [`pace`] keeps the timed ones on absolute deadlines. Each pushes
//! into a [`crate::send::outlet::Outlet`].

pub mod csv;
pub mod evdev;
pub mod pace;
pub mod stdin;
pub mod synth;
