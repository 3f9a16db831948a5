//! Fuzzes the loader through `model.mtl` (loading `model.obj`): see `common.rs`.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_with("model.mtl", data, "model.obj"));
