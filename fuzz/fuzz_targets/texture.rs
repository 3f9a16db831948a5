//! Fuzzes the loader through `tex.png` (loading `model.obj`): see `common.rs`.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_with("tex.png", data, "model.obj"));
