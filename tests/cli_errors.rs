//! Every bad input of the command line, as one table: the arguments, the exit code (2 for a
//! usage error, 1 for a problem of the data) and the words the one-line error must hold.
//! Each case is also checked not to panic and, where it names an output under `{out}`, to
//! leave nothing there: it failed before tracking or writing anything.

mod common;

use common::{error_line, run, stderr, write_seq};
use std::path::PathBuf;

/// The inputs the cases name, in one temporary folder: `{good}` (a 3-frame sequence),
/// `{badgt}` (its ground truth malformed on line 2), `{nogt}` (no ground truth), `{corrupt}`
/// (an unreadable first frame), `{empty}` (an empty img/), `{frameless}` (img/ without
/// images), `{afile}` (a regular file).
struct Fixture {
    dir: tempfile::TempDir,
    names: Vec<(&'static str, PathBuf)>,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let seq = |name: &str| write_seq(&d.join(name), 3);
        let good = seq("good");
        let badgt = seq("badgt");
        std::fs::write(
            badgt.join("groundtruth_rect.txt"),
            "150,90,30,40\n151,91,x,40\n",
        )
        .unwrap();
        let nogt = seq("nogt");
        std::fs::remove_file(nogt.join("groundtruth_rect.txt")).unwrap();
        let corrupt = seq("corrupt");
        std::fs::write(corrupt.join("img/0001.png"), b"garbage").unwrap();
        let empty = d.join("empty");
        std::fs::create_dir_all(empty.join("img")).unwrap();
        let frameless = d.join("frameless");
        std::fs::create_dir_all(frameless.join("img")).unwrap();
        std::fs::write(frameless.join("img/readme.txt"), "x").unwrap();
        let afile = d.join("a-file");
        std::fs::write(&afile, b"x").unwrap();
        let names = vec![
            ("{good}", good),
            ("{badgt}", badgt),
            ("{nogt}", nogt),
            ("{corrupt}", corrupt),
            ("{empty}", empty),
            ("{frameless}", frameless),
            ("{afile}", afile),
            ("{d}", d.to_path_buf()),
        ];
        Fixture { dir, names }
    }

    /// `s` with every placeholder replaced; `{out}` is a fresh path of case `k`.
    fn expand(&self, s: &str, k: usize) -> String {
        let mut s = s.replace("{out}", &self.out(k).display().to_string());
        for (n, p) in &self.names {
            s = s.replace(n, &p.display().to_string());
        }
        s
    }

    fn out(&self, k: usize) -> PathBuf {
        self.dir.path().join(format!("out{k}"))
    }
}

/// (arguments, exit code, words of the error line). Nothing may be written under `{out}`.
const CASES: &[(&[&str], i32, &[&str])] = &[
    // inputs that are not a sequence
    (&["track", "{d}/nope", "--backend", "cpu"], 1, &["nope"]),
    (&["track", "{empty}", "--backend", "cpu"], 1, &["no frames"]),
    (&["track", "{frameless}", "--backend", "cpu"], 1, &["img"]),
    (
        &["track", "{good}/img", "--backend", "cpu"],
        1,
        &["this is the img/ folder of a sequence: give the sequence folder, {good}"],
    ),
    (
        &[
            "track",
            "{corrupt}",
            "--backend",
            "cpu",
            "-o",
            "{out}/r.txt",
        ],
        1,
        &["0001.png"],
    ),
    // the annotation and the first box
    (
        &["track", "{badgt}", "--backend", "cpu"],
        1,
        &["groundtruth_rect.txt:2"],
    ),
    (&["track", "{nogt}", "--backend", "cpu"], 1, &["--init"]),
    // a malformed --init is a usage error (2); a well-formed box outside this frame is a
    // problem of the box against the data (1), said in the user's coordinates
    (
        &["track", "{nogt}", "--backend", "cpu", "--init", "1,2,0,5"],
        2,
        &["--init"],
    ),
    (
        &["track", "{nogt}", "--backend", "cpu", "--init", "1,2,-3,5"],
        2,
        &["--init", "negative width or height"],
    ),
    (
        &["track", "{nogt}", "--backend", "cpu", "--init", "NaN,2,3,5"],
        2,
        &["--init"],
    ),
    (
        &["track", "{nogt}", "--backend", "cpu", "--init", "1,2,3"],
        2,
        &["--init"],
    ),
    (
        &[
            "track",
            "{nogt}",
            "--backend",
            "cpu",
            "--init",
            "900,900,20,20",
        ],
        1,
        &["outside"],
    ),
    (
        &[
            "track",
            "{good}",
            "--backend",
            "cpu",
            "--init",
            "1000,1000,10,10",
            "-o",
            "{out}/r.txt",
        ],
        1,
        &["--init 1000,1000,10,10: the box lies outside the 320x240 frame"],
    ),
    // flags
    (&["track", "{good}", "--backend", "tpu"], 2, &["tpu"]),
    (
        &[
            "track",
            "{good}",
            "--backend",
            "cpu",
            "--init",
            "150,90,30,40",
            "--set",
            "threshold=7",
        ],
        2,
        &["--set threshold=7: must be a number in 0..=1"],
    ),
    // an output where a folder would have to be a regular file
    (
        &[
            "track",
            "{good}",
            "--backend",
            "cpu",
            "-o",
            "{afile}/out.txt",
        ],
        1,
        &["out.txt"],
    ),
    // eval: every flag checked before anything is read, tracked or written
    (
        &[
            "eval",
            "--synth",
            "--set",
            "radius=-1",
            "--results",
            "{out}",
        ],
        2,
        &["--set radius=-1: must be an integer in 0..=15"],
    ),
    (
        &[
            "eval",
            "--synth",
            "--set",
            "clusters=3.9",
            "--results",
            "{out}",
        ],
        2,
        &["--set clusters=3.9: must be an integer in 2..=64"],
    ),
    (
        &[
            "eval",
            "--synth",
            "--set",
            "cf_learning_rate=7",
            "--json",
            "{out}",
        ],
        2,
        &["--set cf_learning_rate=7: must be a number in 0..=1"],
    ),
    // the seed is --seed: a --set seed would be undone by --seed's default
    (
        &["eval", "--synth", "--set", "seed=6", "--results", "{out}"],
        2,
        &["--set seed=6: the seed is the --seed flag here"],
    ),
    (
        &[
            "track",
            "{good}",
            "--backend",
            "cpu",
            "--set",
            "seed=6",
            "-o",
            "{out}",
        ],
        2,
        &["--set seed=6: the seed is the --seed flag here"],
    ),
    (
        &["eval", "--synth", "--set", "raduis=2", "--results", "{out}"],
        2,
        &[r#"--set raduis=2: unknown field "raduis"; did you mean "radius"?"#],
    ),
    (
        &[
            "eval",
            "--synth",
            "--set",
            "colour_norm=off",
            "--results",
            "{out}",
        ],
        2,
        &[r#"--set colour_norm=off: the field "colour_norm" was removed"#],
    ),
    (
        &["eval", "--synth", "--compare", "csrt", "--results", "{out}"],
        2,
        &["--compare \"csrt\": expected NAME=DIR"],
    ),
    (
        &["eval", "--synth", "--compare", "csrt", "--report", "{out}"],
        2,
        &["--compare \"csrt\": expected NAME=DIR"],
    ),
    (
        &[
            "eval",
            "--synth",
            "--compare",
            "csrt=/no/such/dir",
            "--report",
            "{out}",
        ],
        2,
        &["/no/such/dir is not a folder"],
    ),
    (
        &["eval", "--synth", "--compare", "csrt=.", "--json", "{out}"],
        2,
        &["give --report DIR too"],
    ),
    (
        &["eval", "--synth", "--shard", "0/3", "--results", "{out}"],
        2,
        &["--shard \"0/3\": expected K/N"],
    ),
    (
        &["eval", "--synth", "--shard", "4/3", "--results", "{out}"],
        2,
        &["--shard"],
    ),
    (
        &["eval", "--synth", "--resume", "--json", "{out}"],
        2,
        &["--resume", "--results"],
    ),
    (
        &[
            "eval",
            "--synth",
            "--resume",
            "--results",
            "{d}",
            "--merge",
            "{d}",
            "--json",
            "{out}",
        ],
        2,
        &["--merge"],
    ),
    (&["eval", "--json", "{out}"], 2, &["--synth"]),
    (&["eval", "{afile}"], 1, &["a-file"]),
    (
        &["eval", "{d}/nope", "--json", "{out}"],
        1,
        &["nope", "no such folder"],
    ),
    (
        &["eval", "{good}/img", "--results", "{out}"],
        1,
        &["neither an OTB sequence"],
    ),
];

/// A file at `p`, or a folder holding anything (an empty folder, the parent of an output
/// created before the error, holds nothing).
fn written(p: &std::path::Path) -> bool {
    p.is_file() || std::fs::read_dir(p).is_ok_and(|mut r| r.next().is_some())
}

#[test]
fn every_bad_input_is_a_one_line_error() {
    let f = Fixture::new();
    let mut failed = Vec::new();
    for (k, (args, code, words)) in CASES.iter().enumerate() {
        let args: Vec<String> = args.iter().map(|a| f.expand(a, k)).collect();
        assert!(
            !args.iter().any(|a| a.contains('{')),
            "case {k}: an unknown placeholder in {args:?}"
        );
        let argv: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let o = run(&argv);
        let line = error_line(&o);
        let mut why = Vec::new();
        if o.status.code() != Some(*code) {
            why.push(format!("exit {:?}, want {code}", o.status.code()));
        }
        for w in words.iter().map(|w| f.expand(w, k)) {
            if !line.contains(&w) {
                why.push(format!("the error line does not name {w:?}"));
            }
        }
        if stderr(&o).contains("panicked") {
            why.push("panicked".into());
        }
        if args
            .iter()
            .any(|a| a.contains(&*f.out(k).to_string_lossy()))
            && written(&f.out(k))
        {
            why.push(format!("{} was written", f.out(k).display()));
        }
        if !why.is_empty() {
            failed.push(format!(
                "case {k} `llnf-track {}`: {}\n  error line: {line:?}\n  stderr: {}",
                args.join(" "),
                why.join("; "),
                stderr(&o).trim()
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} cases:\n{}",
        failed.len(),
        CASES.len(),
        failed.join("\n")
    );
}
