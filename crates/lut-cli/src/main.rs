//! `lut`: batch correction of fisheye photos with a measured relation-mapping table.

mod calibration;
mod cli;
mod commands;
mod files;
mod inputs;
mod photo;
mod progress;
mod view_args;

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = match &cli.command {
        Command::Build {
            samples,
            output,
            table,
        } => commands::build::run(samples, output, table, &mut out).map(|()| ExitCode::SUCCESS),
        Command::Lookup {
            table,
            rays,
            table_args,
        } => commands::lookup::run(table, rays, table_args, &mut out).map(|()| ExitCode::SUCCESS),
        Command::Undistort(args) => commands::undistort::run(args),
        Command::Export(args) => commands::export::run(args, &mut out).map(|()| ExitCode::SUCCESS),
        Command::Check(args) => commands::check::run(args, &mut out).map(|()| ExitCode::SUCCESS),
        Command::ExportGrid {
            table,
            output,
            table_args,
        } => {
            commands::grid::export(table, output, table_args, &mut out).map(|()| ExitCode::SUCCESS)
        }
        Command::ImportGrid {
            datax,
            datay,
            image,
            output,
            max_phi,
        } => commands::grid::import(datax, datay, image.as_deref(), *max_phi, output, &mut out)
            .map(|()| ExitCode::SUCCESS),
        Command::Samples(args) => {
            commands::samples::run(args, &mut out).map(|()| ExitCode::SUCCESS)
        }
        Command::Target(args) => commands::target::run(args, &mut out).map(|()| ExitCode::SUCCESS),
    };
    let result = result.and_then(|code| {
        out.flush()?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            // The one place the CLI reports an error.
            #[allow(clippy::print_stderr)]
            {
                eprintln!("error: {err:#}");
            }
            ExitCode::FAILURE
        }
    }
}

/// A reader that closed the pipe (`lut lookup ... | head`) is not a failure.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
