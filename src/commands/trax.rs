//! `llnf-track trax`: a TraX v4 server ([`llnf_track::trax`]) on stdin/stdout, or connected
//! to `127.0.0.1:$TRAX_SOCKET` when the client (the VOT toolkit with `socket = true`) set
//! it. Only TraX messages go to stdout; notes and errors go to stderr. Exit code 0 after the
//! client's `quit`, 1 after any error (the client got `quit` with the reason first), 2 for
//! a flag or a `TRAX_SOCKET` that cannot be used.

use crate::cli::TraxArgs;
use anyhow::{Context, Result, bail};
use llnf_track::trax::server::{Ended, Hello, Server, TrackerSession};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

pub(super) fn trax(a: TraxArgs) -> Result<i32> {
    let cfg = a.tracker.config(a.seed)?;
    let socket = match std::env::var("TRAX_SOCKET") {
        Ok(v) if !v.trim().is_empty() => Some(socket_addr(&v)?),
        _ => None,
    };
    // the evaluator first: a missing GPU fails before the hello
    let mut session = TrackerSession::new(cfg, a.tracker.shared.backend, a.tracker.shared.quiet)?;
    let r = match socket {
        Some(addr) => {
            let stream = TcpStream::connect_timeout(&addr, Duration::from_secs(10))
                .with_context(|| format!("TRAX_SOCKET: cannot connect to {addr}"))?;
            let _ = stream.set_nodelay(true);
            let mut input = std::io::BufReader::new(
                stream
                    .try_clone()
                    .with_context(|| format!("TRAX_SOCKET: {addr}"))?,
            );
            Server::new(stream, Hello::default(), true).run(&mut input, &mut session)
        }
        None => {
            let mut input = std::io::stdin().lock();
            Server::new(std::io::stdout().lock(), Hello::default(), true)
                .run(&mut input, &mut session)
        }
    };
    match r {
        Ok(Ended::Quit) => Ok(0),
        Err(reason) => bail!("TraX: {reason}"),
    }
}

/// `TRAX_SOCKET`: a port (on 127.0.0.1, as libtrax reads it) or `HOST:PORT`.
fn socket_addr(v: &str) -> Result<SocketAddr> {
    let v = v.trim();
    if let Ok(port) = v.parse::<u16>() {
        return Ok(SocketAddr::from(([127, 0, 0, 1], port)));
    }
    match v.to_socket_addrs().ok().and_then(|mut a| a.next()) {
        Some(a) => Ok(a),
        None => crate::usage!("TRAX_SOCKET={v:?}: expected a port number (0-65535) or HOST:PORT"),
    }
}
