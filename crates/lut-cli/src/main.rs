//! `lut`: batch correction of fisheye photos with a measured relation-mapping table.

mod cli;
mod commands;
mod files;
#[cfg(test)]
mod fuzz;
mod gyroflow_db;
mod inputs;
mod interrupt;
mod lensfun;
mod outputs;
mod photo;
mod progress;
mod report_text;
mod video;
mod view_args;

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    let mut out = Stdout(std::io::stdout().lock());
    let out = &mut out;
    let result = match &cli.command {
        Command::Build(args) => commands::build::run(args, out).map(success),
        Command::Lookup(args) => commands::lookup::run(args, out).map(success),
        Command::Undistort(args) => commands::undistort::run(args),
        Command::Export(args) => commands::export::run(args, out).map(success),
        Command::Check(args) => commands::check::run(args, out).map(success),
        Command::ExportGrid(args) => commands::grid::export(args, out).map(success),
        Command::ImportGrid(args) => commands::grid::import(args, out).map(success),
        Command::Samples(args) => commands::samples::run(args, out).map(success),
        Command::Target(args) => commands::target::run(args, out).map(success),
        Command::Measure(args) => commands::measure::run(args, out).map(success),
    };
    let result = result.and_then(|code| {
        out.flush()?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            // The one place the CLI reports an error (ignoring a failure to: stderr may be a
            // closed terminal).
            let _ = writeln!(
                std::io::stderr(),
                "error: {}",
                short_numbers(&format!("{err:#}"))
            );
            ExitCode::FAILURE
        }
    }
}

/// A command that ran to its end exits with success.
fn success((): ()) -> ExitCode {
    ExitCode::SUCCESS
}

/// Standard output whose errors say that it was standard output that failed ("No space left on
/// device" alone does not say which file).
struct Stdout<W>(W);

impl<W: Write> Write for Stdout<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(on_stdout)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(on_stdout)
    }
}

fn on_stdout(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("cannot write to standard output: {e}"))
}

/// `text` with every number written out in more than 20 digits (how Rust prints `1e308`) in
/// scientific notation instead, so that an absurd value gives a short message.
fn short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let number = &rest[start..];
        let end = number
            .find(|c: char| !c.is_ascii_digit() && c != '.')
            .unwrap_or(number.len());
        let (digits, after) = number.split_at(end);
        match digits.parse::<f64>() {
            Ok(v) if digits.len() > 20 => out.push_str(&format!("{v:e}")),
            _ => out.push_str(digits),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

/// A reader that closed the pipe (`lut lookup ... | head`) is not a failure.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn long_numbers_are_shortened() {
        let huge = format!("--max-phi {}: expected degrees", 1e308);
        assert_eq!(
            super::short_numbers(&huge),
            "--max-phi 1e308: expected degrees"
        );
        let plain = "line 12: x = 3.25 at byte 1234567";
        assert_eq!(super::short_numbers(plain), plain);
    }
}
