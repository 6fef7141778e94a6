//! Sending: [`outlet`] numbers a source's samples ([`sample`] builds them) into the bounded
//! [`queue`]; [`sender`] drains it into the [`sink`] under the [`limit`]s, counting in [`stats`]
//! and optionally writing what went out to a CSV ([`record`]).

pub mod limit;
pub mod outlet;
pub mod queue;
pub mod record;
pub mod sample;
pub mod sender;
pub mod sink;
pub mod stats;
