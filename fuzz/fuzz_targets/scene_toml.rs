//! Fuzzes the loader through `scene.toml` (loading `scene.toml`): see `common.rs`.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_with("scene.toml", data, "scene.toml"));
