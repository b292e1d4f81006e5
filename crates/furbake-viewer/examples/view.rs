//! Stand-alone `furbake view` for developing the viewer without the main binary:
//! `cargo run -p furbake-viewer --example view -- demo:sphere --screenshot out.png`.

use clap::Parser;

#[derive(Parser)]
#[command(name = "view", about = "Preview a furbake file")]
struct Cli {
    #[command(flatten)]
    view: furbake_viewer::ViewArgs,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = furbake_viewer::run(&cli.view) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
