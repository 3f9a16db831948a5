//! The commands of `srrt`, one file each: its arguments and how it runs. `main.rs` dispatches;
//! `args.rs` holds the argument groups several commands share.

pub mod args;
pub mod bench;
pub mod compare;
pub mod info;
pub mod reference;
pub mod render;
pub mod summary;
pub mod view;
