//! `llnf-track`: parse, install the logger, run, print the error chain, set the exit code
//! (0 ok, 1 error, 2 usage: clap's, and a configuration the flags made invalid). A closed
//! stdout (`llnf-track track … | head -1`) ends the command quietly with 0, as ripgrep
//! does: the reader has what it wanted.

mod cli;
mod commands;

use clap::Parser;

/// The library's log records on stderr, in the CLI's format for its notes:
/// `llnf-track: NOTE`, `llnf-track: warning: …`, `llnf-track: error: …`,
/// `llnf-track: debug: …`. Hand-written (a dozen lines) rather than `env_logger`: the
/// format is fixed by the messages users and tests already read, the level by `-q`/`-v`,
/// and it adds no dependency.
struct StderrLog {
    level: log::LevelFilter,
}

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= self.level && m.target().starts_with("llnf_track")
    }

    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            eprintln!("{}", log_line(r.level(), &r.args().to_string()));
        }
    }

    fn flush(&self) {}
}

/// One record as a line of stderr.
fn log_line(level: log::Level, msg: &str) -> String {
    match level {
        log::Level::Error => format!("llnf-track: error: {msg}"),
        log::Level::Warn => format!("llnf-track: warning: {msg}"),
        log::Level::Info => format!("llnf-track: {msg}"),
        log::Level::Debug | log::Level::Trace => format!("llnf-track: debug: {msg}"),
    }
}

fn main() {
    let cli = cli::Cli::parse();
    let level = cli.log_level();
    // one logger for the process's life: leaked, as `set_logger` wants a `'static`
    if log::set_logger(Box::leak(Box::new(StderrLog { level }))).is_ok() {
        log::set_max_level(level);
    }
    match commands::run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) if broken_pipe(&e) => std::process::exit(0),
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

/// Whether an error comes from a write to a pipe whose reader has gone.
fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use log::Log;

    #[test]
    fn log_lines_keep_the_words_users_read() {
        assert_eq!(
            log_line(log::Level::Warn, "f.png: cannot read frame"),
            "llnf-track: warning: f.png: cannot read frame"
        );
        assert_eq!(
            log_line(log::Level::Info, "backend auto: using the CPU (x)"),
            "llnf-track: backend auto: using the CPU (x)"
        );
        assert!(log_line(log::Level::Debug, "d").starts_with("llnf-track: debug: "));
        // -q keeps warnings, drops notes; only the library's records, not its dependencies'
        let quiet = StderrLog {
            level: log::LevelFilter::Warn,
        };
        let meta = |level, target| log::Metadata::builder().level(level).target(target).build();
        assert!(quiet.enabled(&meta(log::Level::Warn, "llnf_track::eval::runner")));
        assert!(!quiet.enabled(&meta(log::Level::Info, "llnf_track::evaluator")));
        assert!(!quiet.enabled(&meta(log::Level::Warn, "wgpu_core::device")));
    }
}
