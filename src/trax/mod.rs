//! A TraX v4 server: the protocol the VOT toolkit speaks to a tracker it starts as a child
//! process, implemented here without the C library.
//!
//! - [`message`]: one message a line, `@@TRAX:<type>` then `"…"`-quoted arguments
//!   (escapes `\"`, `\\`, `\n`); an argument `key=value` with a key of `[A-Za-z0-9._]`, at
//!   most 64 characters, is a property. Lines without the prefix are ignored.
//! - [`region`]: rectangles `x,y,w,h` (0-based pixels) and polygons `x1,y1,…` (a polygon is
//!   tracked as its axis-aligned box: min/max of its x and of its y).
//! - [`image`]: `file://` paths, `image:W;H;rgb|gray8;<base64>` memory images and
//!   `data:<mime>;<base64>` encoded buffers.
//! - [`server`]: the session — `hello`, then `initialize` (a region; an empty one resets)
//!   followed by the `frame` it applies to, a `state` for every `frame`, `quit`. Anything the
//!   server cannot use ends the session with `quit` and `trax.reason`, never a panic.
//!
//! The exchange, as the toolkit (libtrax 4.0) writes it:
//!
//! ```text
//! S: @@TRAX:hello "trax.version=4" "trax.name=llnf-track" "trax.region=rectangle;polygon;" …
//! C: @@TRAX:initialize "10.0000,20.0000,30.0000,40.0000"
//! C: @@TRAX:frame "file:///seq/color/00000001.jpg"
//! S: @@TRAX:state "10,20,30,40" "confidence=1.0000" "found=1"
//! C: @@TRAX:frame "file:///seq/color/00000002.jpg"
//! S: @@TRAX:state "11.5,20.25,30,40" "confidence=0.8712" "found=1"
//! C: @@TRAX:quit
//! ```

pub mod image;
pub mod message;
mod prefetch;
pub mod region;
pub mod server;
mod session;

pub use message::{Message, MessageType};
pub use region::Region;
pub use server::{Ended, Server, TrackerSession, Tracking};
