//! TraX messages: parsing a line, writing one.
//!
//! A message is one line: `@@TRAX:<type>`, then arguments separated by spaces, each quoted
//! `"…"` with the escapes `\"`, `\\` and `\n`. An argument `key=value` whose key is 1 to 64
//! characters of `[A-Za-z0-9._]` is a property; any other argument is positional (a region,
//! an image). Lines without the prefix are not messages (a client's or a library's log
//! output): [`parse_line`] says `None` for them.

use std::io::BufRead;

/// The prefix of every message.
pub const PREFIX: &[u8] = b"@@TRAX:";

/// The longest line read (a memory or buffer image travels inside one): 256 MiB.
pub const MAX_LINE: usize = 256 << 20;

/// The longest property key.
pub const MAX_KEY: usize = 64;

/// The message types of TraX.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageType {
    Hello,
    Initialize,
    Frame,
    State,
    Quit,
}

impl MessageType {
    pub fn as_str(self) -> &'static str {
        match self {
            MessageType::Hello => "hello",
            MessageType::Initialize => "initialize",
            MessageType::Frame => "frame",
            MessageType::State => "state",
            MessageType::Quit => "quit",
        }
    }

    fn parse(s: &str) -> Option<MessageType> {
        Some(match s {
            "hello" => MessageType::Hello,
            "initialize" => MessageType::Initialize,
            "frame" => MessageType::Frame,
            "state" => MessageType::State,
            "quit" => MessageType::Quit,
            _ => return None,
        })
    }
}

/// One message: its type, its positional arguments and its properties, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    pub kind: MessageType,
    pub args: Vec<String>,
    pub properties: Vec<(String, String)>,
}

impl Message {
    pub fn new(kind: MessageType) -> Message {
        Message {
            kind,
            args: Vec::new(),
            properties: Vec::new(),
        }
    }

    /// Add a positional argument.
    pub fn arg(mut self, a: impl Into<String>) -> Message {
        self.args.push(a.into());
        self
    }

    /// Add a property.
    pub fn property(mut self, key: &str, value: impl Into<String>) -> Message {
        self.properties.push((key.to_string(), value.into()));
        self
    }

    /// The value of a property, if present (the last one when repeated).
    pub fn get(&self, key: &str) -> Option<&str> {
        self.properties
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The message as one line, newline included.
    pub fn to_line(&self) -> String {
        let mut s = String::from("@@TRAX:");
        s += self.kind.as_str();
        for a in &self.args {
            s.push(' ');
            quote_into(&mut s, a);
        }
        for (k, v) in &self.properties {
            s.push(' ');
            quote_into(&mut s, &format!("{k}={v}"));
        }
        s.push('\n');
        s
    }
}

fn quote_into(out: &mut String, a: &str) {
    out.push('"');
    for c in a.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Whether `key` is a property key: 1 to [`MAX_KEY`] characters of `[A-Za-z0-9._]`.
pub fn is_key(key: &str) -> bool {
    !key.is_empty()
        && key.len() <= MAX_KEY
        && key
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'.' || b == b'_')
}

/// Parse one line (without its newline; a trailing `\r` is dropped). `Ok(None)` when the
/// line is not a TraX message (no `@@TRAX:` prefix); an error says what is malformed.
pub fn parse_line(line: &[u8]) -> Result<Option<Message>, String> {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let Some(rest) = line.strip_prefix(PREFIX) else {
        return Ok(None);
    };
    let rest = std::str::from_utf8(rest).map_err(|e| {
        format!(
            "the message is not UTF-8 (byte {} after the prefix)",
            e.valid_up_to()
        )
    })?;
    let name_end = rest
        .find(|c: char| c.is_ascii_whitespace())
        .unwrap_or(rest.len());
    let name = &rest[..name_end];
    let kind = MessageType::parse(name).ok_or_else(|| {
        format!(
            "unknown message type {:?} (expected hello, initialize, frame, state or quit)",
            truncate(name)
        )
    })?;
    let mut msg = Message::new(kind);
    let mut chars = rest[name_end..].chars().peekable();
    let mut index = 0;
    loop {
        while chars.peek().is_some_and(|c| c.is_ascii_whitespace()) {
            chars.next();
        }
        let Some(c) = chars.next() else { break };
        index += 1;
        if c != '"' {
            return Err(format!(
                "argument {index} of {name} does not start with a quote"
            ));
        }
        let mut arg = String::new();
        let mut closed = false;
        while let Some(c) = chars.next() {
            match c {
                '"' => {
                    closed = true;
                    break;
                }
                '\\' => match chars.next() {
                    Some('n') => arg.push('\n'),
                    Some('"') => arg.push('"'),
                    Some('\\') => arg.push('\\'),
                    Some(other) => {
                        arg.push('\\');
                        arg.push(other);
                    }
                    None => break,
                },
                c => arg.push(c),
            }
        }
        if !closed {
            return Err(format!(
                "argument {index} of {name}: unterminated quote at the end of the line"
            ));
        }
        if chars.peek().is_some_and(|c| !c.is_ascii_whitespace()) {
            return Err(format!(
                "argument {index} of {name}: no space after its closing quote"
            ));
        }
        match arg.split_once('=') {
            Some((k, v)) if is_key(k) => msg.properties.push((k.to_string(), v.to_string())),
            _ => msg.args.push(arg),
        }
    }
    Ok(Some(msg))
}

/// At most 40 characters of `s`, for error messages about garbage.
pub fn truncate(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// One line from `r`: the bytes up to (not including) the next `\n`, `Ok(None)` at the end
/// of the input. A line longer than `max` is consumed to its end and returned cut to `max`
/// bytes with `true` (the caller decides: a message that long is an error, other text is
/// ignored), so that memory stays bounded whatever arrives.
pub fn read_line(r: &mut impl BufRead, max: usize) -> std::io::Result<Option<(Vec<u8>, bool)>> {
    let mut line = Vec::new();
    let mut cut = false;
    let mut any = false;
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(any.then_some((line, cut)));
        }
        any = true;
        let (chunk, used, done) = match buf.iter().position(|&b| b == b'\n') {
            Some(i) => (&buf[..i], i + 1, true),
            None => (buf, buf.len(), false),
        };
        let room = max.saturating_sub(line.len());
        if chunk.len() > room {
            cut = true;
        }
        line.extend_from_slice(&chunk[..chunk.len().min(room)]);
        r.consume(used);
        if done {
            return Ok(Some((line, cut)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_what_libtrax_writes() {
        let m = parse_line(b"@@TRAX:initialize \"10.0000,20.0000,30.0000,40.0000\" \r")
            .unwrap()
            .unwrap();
        assert_eq!(m.kind, MessageType::Initialize);
        assert_eq!(m.args, vec!["10.0000,20.0000,30.0000,40.0000"]);
        let m = parse_line(b"@@TRAX:quit \"trax.reason=a \\\"b\\\" \\\\ c\\nd\"")
            .unwrap()
            .unwrap();
        assert_eq!(m.kind, MessageType::Quit);
        assert_eq!(m.get("trax.reason"), Some("a \"b\" \\ c\nd"));
        assert!(m.args.is_empty());
        assert_eq!(
            parse_line(b"@@TRAX:initialize")
                .unwrap()
                .unwrap()
                .args
                .len(),
            0
        );
        // an argument with `=` but no key is positional (a data: image's base64 padding)
        let m = parse_line(b"@@TRAX:frame \"data:image/png;AAA=\"")
            .unwrap()
            .unwrap();
        assert_eq!(m.args, vec!["data:image/png;AAA="]);
        assert!(m.properties.is_empty());
    }

    #[test]
    fn other_lines_are_not_messages_and_malformed_ones_say_why() {
        assert_eq!(parse_line(b"loading the model...").unwrap(), None);
        assert_eq!(parse_line(b"").unwrap(), None);
        let e = parse_line(b"@@TRAX:frame \"file:///a.jpg").unwrap_err();
        assert!(e.contains("unterminated quote"), "{e}");
        let e = parse_line(b"@@TRAX:frame file:///a.jpg").unwrap_err();
        assert!(e.contains("does not start with a quote"), "{e}");
        let e = parse_line(b"@@TRAX:jump \"x\"").unwrap_err();
        assert!(e.contains("unknown message type \"jump\""), "{e}");
        let e = parse_line(b"@@TRAX:frame \"a\"\"b\"").unwrap_err();
        assert!(e.contains("no space after"), "{e}");
        assert!(
            parse_line(b"@@TRAX:frame \"\xff\"")
                .unwrap_err()
                .contains("UTF-8")
        );
    }

    #[test]
    fn written_messages_parse_back() {
        let m = Message::new(MessageType::State)
            .arg("1.5,2,3,4")
            .property("confidence", "0.8700")
            .property("note", "say \"hi\"\\\n");
        let line = m.to_line();
        assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
        let back = parse_line(line.trim_end_matches('\n').as_bytes())
            .unwrap()
            .unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn property_keys() {
        assert!(is_key("trax.region") && is_key("confidence") && is_key("a_b.9"));
        assert!(!is_key("") && !is_key("file:///x") && !is_key("a b"));
        assert!(is_key(&"k".repeat(64)) && !is_key(&"k".repeat(65)));
    }

    #[test]
    fn lines_are_bounded() {
        let mut r = std::io::Cursor::new(b"abcdef\nxy\nlast".to_vec());
        assert_eq!(
            read_line(&mut r, 4).unwrap(),
            Some((b"abcd".to_vec(), true))
        );
        assert_eq!(read_line(&mut r, 4).unwrap(), Some((b"xy".to_vec(), false)));
        assert_eq!(
            read_line(&mut r, 4).unwrap(),
            Some((b"last".to_vec(), false))
        );
        assert_eq!(read_line(&mut r, 4).unwrap(), None);
    }
}
