//! `llnf-track`: parse, run, print the error chain, set the exit code
//! (0 ok, 1 error, 2 usage — clap's).

mod cli;
mod commands;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("llnf-track: error: {}", chain.join(": "));
            std::process::exit(1);
        }
    }
}
