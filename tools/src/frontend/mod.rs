//! Front ends: what a user runs, on top of the bake. [`batch`] (many files, a config, a report,
//! incremental), [`bench`](mod@bench) (speed and memory against a plain read and write), [`inspect`] (what
//! is in a file) and [`samples`] (the models celhull generates for its assets, tests and bench).
//! The `celhull` binary (`main.rs`) is a thin command line over these and [`bake`](mod@crate::bake).
//!
//! A new front end (a server, a language binding's entry points) goes here, or in its own crate
//! over the library; nothing below imports it.

pub mod batch;
pub mod bench;
pub mod inspect;
pub mod samples;
