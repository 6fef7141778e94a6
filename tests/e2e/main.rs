//! End-to-end tests of the `rhythm` binary: real processes, real files, real sockets.

mod daemon;
mod faults;
mod feed_cli;
mod foxglove_peers;
mod learn_cli;
mod live;
mod plot_cli;
mod readme;
mod ros2;
mod sim_cli;
mod support;
mod web;
