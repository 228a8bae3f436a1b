//! `llnf-track trax`, the TraX v4 server the VOT toolkit drives: the boxes it answers are
//! `track`'s (same seed), re-initialisation restarts it, the three image kinds give the
//! same boxes, the socket transport works, and garbage ends in `quit` with the reason and a
//! non-zero exit, never a hang. Property tests: the parsers never panic on random lines.

mod common;

use common::bin;
use llnf_track::BBox;
use llnf_track::eval::formats::format_box;
use llnf_track::trax::image::{ImageRef, base64_encode};
use llnf_track::trax::message::{Message, MessageType, parse_line};
use llnf_track::trax::region::{Region, format_rectangle};
use proptest::prelude::*;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Only catches a hang: a session that should end at once gets this long.
const HANG: Duration = Duration::from_secs(30);

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Run {
    /// Every stdout line, each of which must be a TraX message.
    fn messages(&self) -> Vec<Message> {
        self.stdout
            .lines()
            .map(|l| match parse_line(l.as_bytes()) {
                Ok(Some(m)) => m,
                other => panic!("stdout line {l:?} is not a TraX message: {other:?}"),
            })
            .collect()
    }

    fn states(&self) -> Vec<Message> {
        self.messages()
            .into_iter()
            .filter(|m| m.kind == MessageType::State)
            .collect()
    }

    /// The trax.reason of the final quit (which must be there).
    fn quit_reason(&self) -> String {
        let m = self.messages();
        let last = m.last().expect("some output");
        assert_eq!(last.kind, MessageType::Quit, "{}", self.stdout);
        last.get("trax.reason")
            .expect("quit carries trax.reason")
            .to_string()
    }
}

/// Run `llnf-track trax ARGS` with `input` on stdin (then closed), killed after [`HANG`].
fn trax(args: &[&str], input: &[u8]) -> Run {
    trax_env(args, input, &[])
}

fn trax_env(args: &[&str], input: &[u8], env: &[(&str, &str)]) -> Run {
    let mut c = bin();
    c.arg("trax").args(args).env_remove("TRAX_SOCKET");
    for (k, v) in env {
        c.env(k, v);
    }
    let mut child = c
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    // the server may stop reading early (an error): a broken pipe here is expected
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let o = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let e = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > HANG {
            let _ = child.kill();
            panic!("llnf-track trax {args:?} hung (killed after {HANG:?})");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    writer.join().unwrap();
    Run {
        code: status.code(),
        stdout: o.join().unwrap(),
        stderr: e.join().unwrap(),
    }
}

fn file_url(p: &Path) -> String {
    format!("file://{}", p.canonicalize().unwrap().display())
}

/// The frame at `p` as a TraX memory image (`image:W;H;rgb;<base64 rows>`).
fn memory_image(p: &Path) -> String {
    let f = llnf_track::Frame::load(p).unwrap();
    format!(
        "image:{};{};rgb;{}",
        f.width,
        f.height,
        base64_encode(&f.rgb)
    )
}

/// `initialize` on `init`, then every frame, then `quit`.
fn session(init: &BBox, frames: &[String]) -> String {
    let mut s = Message::new(MessageType::Initialize)
        .arg(format_rectangle(init))
        .to_line();
    for f in frames {
        s += &Message::new(MessageType::Frame).arg(f.clone()).to_line();
    }
    s + "@@TRAX:quit\n"
}

/// A state's box.
fn state_box(m: &Message) -> BBox {
    Region::parse(&m.args[0]).unwrap().bbox()
}

fn seq_frames(seq: &Path) -> Vec<PathBuf> {
    llnf_track::eval::formats::open_sequence(seq, None)
        .unwrap()
        .frames
}

/// A written test sequence of `n` frames in `dir`: its folder, first ground-truth box and
/// frame files.
fn test_seq(dir: &Path, n: usize) -> (PathBuf, BBox, Vec<PathBuf>) {
    let seq = common::write_seq(dir, n);
    let s = llnf_track::eval::formats::open_sequence(&seq, None).unwrap();
    (seq, s.groundtruth[0].unwrap(), s.frames)
}

/// `track`'s boxes (OTB lines) and `.scores.csv` lines (`frame,found,score`, header
/// dropped) for `seq` with these flags.
fn track_lines(seq: &Path, flags: &[&str]) -> (Vec<String>, Vec<String>) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("track.txt");
    let o = bin()
        .arg("track")
        .arg(seq)
        .args(["--seed", "3", "-q", "-o"])
        .arg(&out)
        .args(flags)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .lines()
            .map(str::to_string)
            .collect()
    };
    let scores = read(&d.path().join("track.scores.csv"));
    assert_eq!(scores[0], "frame,found,score");
    (read(&out), scores[1..].to_vec())
}

/// Through TraX the boxes are `track`'s: same frames, same first box, same seed; and each
/// state's `confidence` and `found` are that frame's line of `track`'s `.scores.csv`
/// (4 decimals both). Returns the `(found, confidence)` of every state.
fn assert_trax_equals_track(seq: &Path, flags: &[&str]) -> Vec<(String, String)> {
    let s = llnf_track::eval::formats::open_sequence(seq, None).unwrap();
    let init = s.groundtruth[0].unwrap();
    let urls: Vec<String> = s.frames.iter().map(|p| file_url(p)).collect();
    let mut args = vec!["--seed", "3", "-q"];
    args.extend_from_slice(flags);
    let r = trax(&args, session(&init, &urls).as_bytes());
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let ours: Vec<String> = r
        .states()
        .iter()
        .map(|m| format_box(&state_box(m)))
        .collect();
    let (theirs, scores) = track_lines(seq, flags);
    assert_eq!(ours.len(), theirs.len());
    if let Some(i) = (0..ours.len()).find(|&i| ours[i] != theirs[i]) {
        panic!(
            "frame {}: trax {} != track {} ({flags:?})",
            i + 1,
            ours[i],
            theirs[i]
        );
    }
    assert_eq!(scores.len(), ours.len());
    let mut flags_scores = Vec::new();
    for (i, (m, line)) in r.states().iter().zip(&scores).enumerate() {
        let (found, conf) = (m.get("found").unwrap(), m.get("confidence").unwrap());
        assert_eq!(
            format!("{},{found},{conf}", i + 1),
            *line,
            "frame {}: trax found={found} confidence={conf}, track's .scores.csv {line}",
            i + 1
        );
        flags_scores.push((found.to_string(), conf.to_string()));
    }
    flags_scores
}

/// The confidence and found flag of every frame are `track`'s, on a scene the target
/// leaves: the smooth scene's first 9 frames, then 5 grey ones. Both flags occur and the
/// confidence changes from frame to frame, so a state answering another frame's values
/// (the previous one's, a constant) fails.
#[test]
fn confidence_and_found_equal_tracks_scores_file() {
    let d = tempfile::tempdir().unwrap();
    let (seq, _, frames) = test_seq(d.path(), 14);
    let grey = llnf_track::Frame::from_rgb(320, 240, vec![128; 320 * 240 * 3]).unwrap();
    for p in &frames[9..] {
        grey.save(p).unwrap();
    }
    let fs = assert_trax_equals_track(&seq, &["--backend", "cpu"]);
    assert!(
        fs.iter().any(|f| f.0 == "1") && fs.iter().any(|f| f.0 == "0"),
        "{fs:?}"
    );
    let changes = fs.windows(2).filter(|w| w[0].1 != w[1].1).count();
    assert!(changes >= 8, "confidences {fs:?}");
}

#[test]
fn boxes_equal_track_on_crossing_cpu() {
    let Some(seq) = common::crossing("boxes_equal_track_on_crossing_cpu") else {
        return;
    };
    assert_trax_equals_track(&seq, &["--backend", "cpu"]);
}

#[test]
fn boxes_equal_track_on_the_gpu() {
    if common::gpu("boxes_equal_track_on_the_gpu").is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let seq = common::write_seq(d.path(), 12);
    assert_trax_equals_track(&seq, &["--backend", "gpu"]);
}

#[test]
fn reinitialisation_restarts_and_images_of_every_kind_agree() {
    let d = tempfile::tempdir().unwrap();
    let (_, init, frames) = test_seq(d.path(), 8);
    let urls: Vec<String> = frames.iter().map(|p| file_url(p)).collect();
    let memory: Vec<String> = frames.iter().map(|p| memory_image(p)).collect();
    let buffer: Vec<String> = frames
        .iter()
        .map(|p| {
            format!(
                "data:image/png;{}",
                base64_encode(&std::fs::read(p).unwrap())
            )
        })
        .collect();
    // file paths, then an empty initialize (reset), then the same run on memory images, then
    // a re-initialisation straight away on buffer images
    let mut input = session(&init, &urls).replace("@@TRAX:quit\n", "@@TRAX:initialize\n");
    input += &session(&init, &memory).replace("@@TRAX:quit\n", "");
    input += &session(&init, &buffer);
    let r = trax(&["--backend", "cpu", "--seed", "3"], input.as_bytes());
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let st: Vec<String> = r.states().iter().map(|m| m.args[0].clone()).collect();
    assert_eq!(st.len(), 3 * frames.len());
    let n = frames.len();
    assert_eq!(st[..n], st[n..2 * n], "a restart is a fresh tracker");
    assert_eq!(st[..n], st[2 * n..], "buffer images track as file paths");
    assert_eq!(state_box(&r.states()[0]), init);
    // nothing but TraX on stdout, the first message the hello
    let m = r.messages();
    assert_eq!(m[0].kind, MessageType::Hello);
    assert_eq!(m[0].get("trax.channels"), Some("color;"));
}

/// Between an answer and the next request the server starts on the next numbered file
/// (the look-ahead). A client that asks for another frame (a skip, a repeat, a jump back)
/// gets what it gets without the look-ahead: the same frames sent as memory images, which
/// are never looked ahead at, give the same states.
#[test]
fn a_frame_other_than_the_one_looked_ahead_at_tracks_as_without_it() {
    let d = tempfile::tempdir().unwrap();
    let (_, init, frames) = test_seq(d.path(), 8);
    let order = [0, 1, 2, 4, 3, 3, 5, 1, 2, 6, 7];
    let urls: Vec<String> = order.iter().map(|&k| file_url(&frames[k])).collect();
    let memory: Vec<String> = order.iter().map(|&k| memory_image(&frames[k])).collect();
    // the default, and the paper preset through the same session path (it loses this
    // scene at once, so the undo of its random draws is checked in tests/tracking.rs)
    for preset in ["default", "paper"] {
        let states = |input: String| {
            let args = ["--backend", "cpu", "--seed", "3", "--preset", preset];
            let r = trax(&args, input.as_bytes());
            assert_eq!(r.code, Some(0), "{}", r.stderr);
            r.states()
                .iter()
                .map(|m| m.to_line())
                .collect::<Vec<String>>()
        };
        let (paths, images) = (
            states(session(&init, &urls)),
            states(session(&init, &memory)),
        );
        assert_eq!(paths.len(), order.len());
        for (k, (a, b)) in paths.iter().zip(&images).enumerate() {
            assert_eq!(a, b, "{preset}: request {} (frame {})", k + 1, order[k] + 1);
        }
    }
}

#[test]
fn a_polygon_starts_on_its_axis_aligned_box() {
    let d = tempfile::tempdir().unwrap();
    let (_, b, frames) = test_seq(d.path(), 2);
    // a diamond inside the box touching its four sides
    let poly = format!(
        "{},{},{},{},{},{},{},{}",
        b.x + b.w / 2.0,
        b.y,
        b.x + b.w,
        b.y + b.h / 2.0,
        b.x + b.w / 2.0,
        b.y + b.h,
        b.x,
        b.y + b.h / 2.0
    );
    let input = format!(
        "@@TRAX:initialize \"{poly}\"\n@@TRAX:frame \"{}\"\n@@TRAX:quit\n",
        file_url(&frames[0])
    );
    let r = trax(&["--backend", "cpu"], input.as_bytes());
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let got = state_box(&r.states()[0]);
    assert!(
        (got.x - b.x).abs() < 1e-3 && (got.w - b.w).abs() < 1e-3,
        "{got} vs {b}"
    );
    assert!(
        (got.y - b.y).abs() < 1e-3 && (got.h - b.h).abs() < 1e-3,
        "{got} vs {b}"
    );
    assert!(
        r.messages()[0]
            .get("trax.description")
            .unwrap()
            .contains("polygon region is tracked as its axis-aligned box")
    );
}

/// Each kind of garbage: exit 1, `quit` with the reason on stdout, the reason on stderr.
#[test]
fn garbage_ends_in_quit_and_a_non_zero_exit() {
    let d = tempfile::tempdir().unwrap();
    let seq = common::write_seq(d.path(), 1);
    let f0 = file_url(&seq_frames(&seq)[0]);
    // random bytes, fixed seed: no prefix, so no message, then the end of the input
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect();
    let mut prefixed = b"@@TRAX:".to_vec();
    prefixed.extend_from_slice(&random);
    let cases: [(&str, Vec<u8>, &str); 8] = [
        ("random bytes", random, "closed the connection without quit"),
        ("random message", prefixed, "message 1:"),
        (
            "unterminated quote",
            b"@@TRAX:initialize \"10,20,30,40\n".to_vec(),
            "unterminated quote",
        ),
        (
            "region of NaNs",
            b"@@TRAX:initialize \"nan,nan,nan,nan\"\n".to_vec(),
            "not a finite number",
        ),
        (
            "missing file",
            b"@@TRAX:initialize \"1,1,5,5\"\n@@TRAX:frame \"file:///no/such/00000001.jpg\"\n"
                .to_vec(),
            "frame 1: /no/such/00000001.jpg",
        ),
        (
            "zero-size box",
            format!("@@TRAX:initialize \"1,1,0,5\"\n@@TRAX:frame \"{f0}\"\n").into_bytes(),
            "positive",
        ),
        (
            "frame before initialize",
            format!("@@TRAX:frame \"{f0}\"\n").into_bytes(),
            "before initialize",
        ),
        ("empty input", Vec::new(), "without quit"),
    ];
    for (what, input, why) in cases {
        let t = Instant::now();
        let r = trax(&["--backend", "cpu"], &input);
        let secs = t.elapsed().as_secs_f64();
        assert_quit(what, &r, why);
        eprintln!("{what}: exit 1 after {secs:.2} s");
    }
}

/// A session that ended on bad input: exit 1, `quit` naming `why`, the same reason as the
/// last line of stderr, no panic.
fn assert_quit(what: &str, r: &Run, why: &str) {
    assert_eq!(r.code, Some(1), "{what}: {}", r.stderr);
    let reason = r.quit_reason();
    assert!(reason.contains(why), "{what}: {reason}");
    let line = r.stderr.lines().last().unwrap_or_default();
    assert!(
        line.starts_with("llnf-track: error: TraX: ") && line.contains(why),
        "{what}: {}",
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "{what}: {}", r.stderr);
}

/// The two ends of a session that garbage cannot reach: a message line longer than the
/// 256 MiB limit (after a frame tracked), and a frame of another size than the first one
/// mid-session. Each: exit 1, `quit` naming the reason, the states before it answered.
#[test]
fn an_oversized_line_or_a_frame_of_another_size_ends_the_session() {
    let d = tempfile::tempdir().unwrap();
    let (_, init, frames) = test_seq(d.path(), 2);
    let start = session(&init, &[file_url(&frames[0])]).replace("@@TRAX:quit\n", "");
    // 256 MiB + 1 bytes of an argument, then the newline
    let mut long = start.clone().into_bytes();
    long.extend_from_slice(b"@@TRAX:frame \"");
    long.resize(long.len() + (256 << 20) + 1, b'a');
    long.extend_from_slice(b"\"\n@@TRAX:quit\n");
    let small = llnf_track::Frame::from_rgb(160, 120, vec![90; 160 * 120 * 3]).unwrap();
    let other_size = start.clone()
        + &Message::new(MessageType::Frame)
            .arg(format!("image:160;120;rgb;{}", base64_encode(&small.rgb)))
            .to_line()
        + "@@TRAX:quit\n";
    for (what, input, why) in [
        ("oversized line", long, "message 3: longer than 256 MiB"),
        (
            "frame of another size",
            other_size.into_bytes(),
            "frame 2: frame is 160x120, but the tracker was initialised on 320x240",
        ),
    ] {
        let r = trax(&["--backend", "cpu"], &input);
        assert_eq!(r.states().len(), 1, "{what}: {}", r.stdout);
        eprintln!("{what}: quit with {:?}", r.quit_reason());
        assert_quit(what, &r, why);
    }
}

#[test]
fn socket_transport_and_bad_socket_values() {
    let d = tempfile::tempdir().unwrap();
    let (_, init, frames) = test_seq(d.path(), 3);
    let urls: Vec<String> = frames.iter().map(|p| file_url(p)).collect();
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port().to_string();
    let input = session(&init, &urls);
    let server = std::thread::spawn(move || {
        let (mut conn, _) = listener.accept().unwrap();
        conn.set_read_timeout(Some(HANG)).unwrap();
        conn.write_all(input.as_bytes()).unwrap();
        let mut got = String::new();
        conn.read_to_string(&mut got).unwrap();
        got
    });
    let r = trax_env(&["--backend", "cpu"], b"", &[("TRAX_SOCKET", &port)]);
    let got = server.join().unwrap();
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stdout, "", "nothing on stdout with a socket");
    let states = got
        .lines()
        .filter(|l| l.starts_with("@@TRAX:state "))
        .count();
    assert_eq!(states, 3, "{got}");
    assert!(got.starts_with("@@TRAX:hello "));

    let r = trax_env(&["--backend", "cpu"], b"", &[("TRAX_SOCKET", "not-a-port")]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("TRAX_SOCKET=\"not-a-port\""),
        "{}",
        r.stderr
    );
    assert_eq!(r.stdout, "");
    let r = trax(&["--set", "threshold=7"], b"");
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("threshold"), "{}", r.stderr);
    assert_eq!(r.stdout, "", "no hello before the flags are checked");
}

/// A minimal tracker for sessions driven in-process: holds the first box.
struct Hold(Option<BBox>);

impl llnf_track::trax::Tracking for Hold {
    fn start(&mut self, _: &llnf_track::Frame, b: BBox) -> llnf_track::Result<llnf_track::Track> {
        if !b.is_valid() {
            return Err(llnf_track::Error::Input("bad box".into()));
        }
        self.0 = Some(b);
        self.next(&llnf_track::Frame::from_rgb(1, 1, vec![0; 3])?)
    }
    fn next(&mut self, _: &llnf_track::Frame) -> llnf_track::Result<llnf_track::Track> {
        Ok(llnf_track::Track {
            bbox: self.0.ok_or(llnf_track::Error::NotInitialised)?,
            found: true,
            score: 1.0,
        })
    }
    fn reset(&mut self) {
        self.0 = None;
    }
}

fn message_words() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("@@TRAX:initialize".to_string()),
        Just("@@TRAX:frame".to_string()),
        Just("@@TRAX:quit".to_string()),
        Just("@@TRAX:state".to_string()),
        Just("\"image:2;2;gray8;AAAAAA==\"".to_string()),
        Just("\"data:image/png;AAAA\"".to_string()),
        Just("\"1,1,1,1\"".to_string()),
        Just("\"nan,1,1,1\"".to_string()),
        Just("\"0,0,1,0,1,1\"".to_string()),
        Just("\"a=b\"".to_string()),
        Just("\"".to_string()),
        Just("\\".to_string()),
        Just("\n".to_string()),
        "\\PC{0,8}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_lines_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200), prefix in any::<bool>()) {
        let mut line = if prefix { b"@@TRAX:".to_vec() } else { Vec::new() };
        line.extend(bytes);
        if let Ok(Some(m)) = parse_line(&line) {
            for a in &m.args {
                let _ = Region::parse(a);
                if let Ok(i) = ImageRef::parse(a)
                    && !matches!(i, ImageRef::Path(_))
                {
                    let _ = i.load();
                }
            }
        }
    }

    #[test]
    fn messages_round_trip(
        kind in prop_oneof![Just(MessageType::Frame), Just(MessageType::State), Just(MessageType::Quit)],
        args in prop::collection::vec("[^=]{0,12}", 0..3),
        props in prop::collection::vec(("[A-Za-z0-9._]{1,64}", "\\PC{0,12}"), 0..3),
    ) {
        let mut m = Message::new(kind);
        for a in args { m = m.arg(a); }
        for (k, v) in props { m = m.property(&k, v); }
        let line = m.to_line();
        prop_assert_eq!(line.matches('\n').count(), 1);
        prop_assert_eq!(parse_line(line.trim_end_matches('\n').as_bytes()).unwrap(), Some(m));
    }

    #[test]
    fn regions_are_usable_or_refused(v in prop::collection::vec(prop_oneof![
        any::<f32>().prop_map(|f| f.to_string()), "[-0-9.eEinfaN]{0,6}"], 0..10)) {
        if let Ok(r) = Region::parse(&v.join(",")) {
            let b = r.bbox();
            prop_assert!(b.x.is_finite() && b.y.is_finite() && b.w >= 0.0 && b.h >= 0.0);
        }
    }

    #[test]
    fn random_sessions_end_with_quit_or_an_error(words in prop::collection::vec(message_words(), 0..24)) {
        let input = words.join(" ");
        let mut out = Vec::new();
        let r = llnf_track::trax::Server::new(&mut out, Default::default(), false)
            .run(&mut std::io::Cursor::new(input.into_bytes()), &mut Hold(None));
        let text = String::from_utf8(out).unwrap();
        let last = text.lines().last().unwrap();
        match r {
            Ok(_) => prop_assert!(!last.starts_with("@@TRAX:quit")),
            Err(e) => {
                let m = parse_line(last.as_bytes()).unwrap().unwrap();
                prop_assert_eq!(m.kind, MessageType::Quit);
                prop_assert_eq!(m.get("trax.reason"), Some(e.as_str()));
            }
        }
    }
}
