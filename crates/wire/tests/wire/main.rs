//! Integration tests of rhythm-wire, one binary with a module per area.

mod alloc;
mod auth;
mod fixtures;
mod layout;
mod mutation;
mod properties;
mod protocol_doc;
mod python;
mod rejection;
mod round_trip;
