//! Fuzzes the loader through `input.gltf` (loading `input.gltf`): see `common.rs`.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::load_with("input.gltf", data, "input.gltf"));
