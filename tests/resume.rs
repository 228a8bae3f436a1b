//! Runs that survive being killed: `eval --results DIR` writes each run's files atomically
//! as the run ends, and `eval --resume` continues a run killed with SIGKILL (or stopped with
//! SIGINT) to the same JSON as one uninterrupted run (timings aside).

mod common;

use common::bin;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SEQS: usize = 6;

/// Sequence `k` of the corpus: its scene (each a different path, speed or size) and length.
const SCENES: [(&str, usize); SEQS] = [
    ("smooth", 30),
    ("fast", 29),
    ("scale", 28),
    ("pan", 27),
    ("illumination", 26),
    ("distractor", 25),
];

/// A corpus folder of `SEQS` small OTB sequences, each another scene and length, so that a
/// record read back for the wrong sequence changes its row's frames and scores.
fn corpus(root: &Path) -> PathBuf {
    let c = root.join("corpus");
    for (k, (scene, frames)) in SCENES.iter().enumerate() {
        common::write_scene(&c, &format!("seq{k}"), scene, 1, *frames);
    }
    c
}

/// The length of the sequence a run file's stem (`seq<k>...`) names.
fn frames_of(stem: &str) -> usize {
    let k: usize = stem[3..4].parse().unwrap();
    SCENES[k].1
}

fn eval(corpus: &Path, results: &Path, json: &Path, resume: bool) -> Command {
    let mut c = bin();
    c.arg("eval")
        .arg(corpus)
        .args(["--backend", "cpu", "--jobs", "1", "--seed", "0,1"])
        .arg("--results")
        .arg(results)
        .arg("--json")
        .arg(json);
    if resume {
        c.arg("--resume");
    }
    c
}

fn records(dir: &Path) -> usize {
    std::fs::read_dir(dir).map_or(0, |r| {
        r.filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".run.json")
        })
        .count()
    })
}

/// Every run of the folder whose record is there has its complete boxes and scores, and no
/// file is half written under a final name.
fn check_complete(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if let Some(stem) = name.strip_suffix(".run.json") {
            let n = frames_of(stem);
            let boxes = std::fs::read_to_string(dir.join(format!("{stem}.txt"))).unwrap();
            assert_eq!(boxes.lines().count(), n, "{stem}.txt");
            let scores = std::fs::read_to_string(dir.join(format!("{stem}.scores.csv"))).unwrap();
            assert_eq!(scores.lines().count(), n + 1, "{stem}.scores.csv");
            let v: serde_json::Value =
                serde_json::from_slice(&std::fs::read(dir.join(&name)).unwrap()).unwrap();
            assert_eq!(v["result"]["tracks"].as_array().unwrap().len(), n);
        }
    }
}

/// Every record of `dir` (name → bytes): a run tracked again would write other timings.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".run.json"))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// The records of `before` are in `dir` unchanged, byte for byte (timings included): the
/// resumed eval did not track those runs again.
fn not_tracked_again(before: &std::collections::BTreeMap<String, Vec<u8>>, dir: &Path) {
    let now = snapshot(dir);
    for (name, bytes) in before {
        assert!(
            now.get(name) == Some(bytes),
            "{name} was rewritten: --resume tracked a recorded run again"
        );
    }
}

/// The JSON without what differs between two runs of the same work: the timings.
fn without_timings(p: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    for s in v["sequences"].as_array_mut().unwrap() {
        for k in ["tracker_fps", "e2e_fps", "init_ms"] {
            s.as_object_mut().unwrap().remove(k).expect(k);
        }
    }
    // the speeds anywhere else (the means, the protocols' per-seed rows)
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                for k in ["tracker_fps", "e2e_fps", "init_ms"] {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

/// Start `cmd`, wait until `dir` holds at least `n` records, then `stop` it; its exit status.
fn stop_after(
    mut cmd: Command,
    dir: &Path,
    n: usize,
    stop: impl Fn(&mut std::process::Child),
) -> std::process::Output {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while records(dir) < n && t.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    stop(&mut child);
    child.wait_with_output().unwrap()
}

#[test]
fn killed_runs_resume_to_the_same_json() {
    let d = tempfile::tempdir().unwrap();
    let corpus = corpus(d.path());
    let total = 2 * SEQS;
    // the uninterrupted run
    let (whole, whole_json) = (d.path().join("whole"), d.path().join("whole.json"));
    let o = eval(&corpus, &whole, &whole_json, false).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(records(&whole), total);
    // the sequences' rows differ: in frames, and in mean IoU within each seed
    let rows = |p: &Path| -> Vec<(String, u64, u64, f64)> {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
        v["sequences"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["name"].as_str().unwrap().to_string(),
                    r["seed"].as_u64().unwrap(),
                    r["frames"].as_u64().unwrap(),
                    r["mean_iou"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let whole_rows = rows(&whole_json);
    for a in &whole_rows {
        assert_eq!(a.2 as usize, frames_of(&a.0), "{a:?}");
        for b in &whole_rows {
            if a.0 != b.0 && a.1 == b.1 {
                assert_ne!(a.3, b.3, "{a:?} and {b:?} score alike");
            }
        }
    }
    // killed (SIGKILL) twice mid-way, resumed each time
    let (res, json) = (d.path().join("res"), d.path().join("res.json"));
    let o = stop_after(eval(&corpus, &res, &json, false), &res, 1, |c| {
        c.kill().unwrap()
    });
    assert_eq!(o.status.code(), None, "killed by a signal, not finished");
    let first = records(&res);
    assert!(
        (1..total).contains(&first),
        "killed mid-way: {first} of {total}"
    );
    check_complete(&res);
    let after_first = snapshot(&res);
    let o = stop_after(eval(&corpus, &res, &json, true), &res, first + 2, |c| {
        c.kill().unwrap()
    });
    assert_eq!(o.status.code(), None);
    let second = records(&res);
    assert!(
        second >= first + 2,
        "the resumed run made no progress: {second} records after {first}"
    );
    check_complete(&res);
    not_tracked_again(&after_first, &res);
    let after_second = snapshot(&res);
    let o = eval(&corpus, &res, &json, true).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let said = format!(
        "--resume: {second} of {total} runs complete in {}, {} to track",
        res.display(),
        total - second
    );
    assert!(err.contains(&said), "no {said:?} in {err}");
    assert_eq!(records(&res), total);
    check_complete(&res);
    not_tracked_again(&after_second, &res);
    // the JSON reports the recorded runs with their recorded timings
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for (name, bytes) in &after_second {
        let rec: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        let row = v["sequences"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == rec["sequence"] && r["seed"] == rec["seed"])
            .unwrap_or_else(|| panic!("{name}: no row"));
        assert_eq!(row["init_ms"], rec["result"]["init_ms"], "{name}");
    }
    assert_eq!(without_timings(&json), without_timings(&whole_json));
    // the boxes files are the uninterrupted run's, byte for byte
    for k in 0..SEQS {
        let f = format!("seq{k}.default-kmeans-plain.seed1.txt");
        assert_eq!(
            std::fs::read(res.join(&f)).unwrap(),
            std::fs::read(whole.join(&f)).unwrap(),
            "{f}"
        );
    }
    // an unreadable record: said, and that run (only) tracked again
    let broken = res.join("seq0.default-kmeans-plain.seed0.run.json");
    std::fs::write(&broken, b"{ not json").unwrap();
    let complete = snapshot(&res);
    let o = eval(&corpus, &res, &json, true).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(&format!("{}: not a run record", broken.display()))
            && err.contains(&format!("{} of {total} runs complete", total - 1)),
        "{err}"
    );
    let mut others = complete.clone();
    others.remove("seq0.default-kmeans-plain.seed0.run.json");
    not_tracked_again(&others, &res);
    check_complete(&res);
    assert_eq!(without_timings(&json), without_timings(&whole_json));
    // a record of another run under the same name (one seed and variant: the files are
    // named by sequence alone) is refused before anything is tracked, not mixed in
    let other = d.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    let rec = std::fs::read(res.join("seq0.default-kmeans-plain.seed1.run.json")).unwrap();
    std::fs::write(other.join("seq0.run.json"), rec).unwrap();
    let o = bin()
        .arg("eval")
        .arg(&corpus)
        .args(["--backend", "cpu", "--seed", "0", "--resume", "--results"])
        .arg(&other)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("seq0.run.json") && err.contains("seed 1"),
        "{err}"
    );
    assert_eq!(records(&other), 1, "nothing tracked");
}

#[cfg(unix)]
#[test]
fn sigint_keeps_the_complete_runs_and_says_how_to_resume() {
    let d = tempfile::tempdir().unwrap();
    let corpus = corpus(d.path());
    let (res, json) = (d.path().join("res"), d.path().join("res.json"));
    let o = stop_after(eval(&corpus, &res, &json, false), &res, 1, |c| {
        let ok = Command::new("kill")
            .args(["-INT", &c.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    });
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted") && err.contains("--resume"),
        "{err}"
    );
    assert!(!json.exists(), "no half JSON left behind");
    check_complete(&res);
    let leftovers: Vec<_> = std::fs::read_dir(&res)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let o = eval(&corpus, &res, &json, true).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(records(&res), 2 * SEQS);
}

#[test]
fn resume_needs_results() {
    let o = bin()
        .args(["eval", "--synth", "--resume"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--results"));
}
