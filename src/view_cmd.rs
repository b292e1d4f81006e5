//! `furbake view`: the viewer's arguments and their run. (The argument struct moves here from
//! the viewer crate, so that no library depends on clap: issue 9, item 6.)

use std::process::ExitCode;

pub use furbake_viewer::ViewArgs;

pub fn run(args: &ViewArgs) -> anyhow::Result<ExitCode> {
    furbake_viewer::run(args)?;
    Ok(ExitCode::SUCCESS)
}
