//! Fuzzes the loader through `input.glb` (loading `input.glb`): see `common.rs`.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_with("input.glb", data, "input.glb"));
