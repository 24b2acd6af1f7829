//! Native entry point: the desktop app by default, CLI subcommands otherwise.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> anyhow::Result<()> {
    scenewalk::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {}
