//! `furbake study`: the study's arguments and their run. (The argument struct moves here from
//! the study crate, so that no library depends on clap: issue 9, item 6.)

use std::process::ExitCode;

pub use furbake_study::StudyArgs;

pub fn run(args: &StudyArgs) -> anyhow::Result<ExitCode> {
    furbake_study::run(args)?;
    Ok(ExitCode::SUCCESS)
}
