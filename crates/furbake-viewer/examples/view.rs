//! `furbake view` without the rest of the CLI, for working on the viewer alone:
//! `cargo run -p furbake-viewer --example view -- FILE [--screenshot out.png] ...`
//! (same arguments as `furbake view`).

use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    view: furbake_viewer::ViewArgs,
}

fn main() -> anyhow::Result<()> {
    furbake_viewer::run(&Cli::parse().view)
}
