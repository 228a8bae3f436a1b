//! `llnf-track`: parse, run, print the error chain, set the exit code
//! (0 ok, 1 error, 2 usage: clap's, and a configuration the flags made invalid).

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
            let usage = e.chain().any(|c| {
                c.is::<cli::Usage>()
                    || matches!(
                        c.downcast_ref::<llnf_track::Error>(),
                        Some(llnf_track::Error::Config(_))
                    )
            });
            std::process::exit(if usage { 2 } else { 1 });
        }
    }
}
