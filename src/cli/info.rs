//! `srrt info`: the adapter, the features the renderer uses and the limits it depends on.

use anyhow::Result;
use srrt::{AdapterChoice, Gpu};

pub fn run(choice: &AdapterChoice) -> Result<()> {
    let gpu = Gpu::new(choice)?;
    println!("{}", gpu.describe());
    Ok(())
}
