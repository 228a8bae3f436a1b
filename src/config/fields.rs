//! One description per field of [`TrackerConfig`]: its `--set` name, stage, type, range,
//! unit, where its value comes from (the paper, a resolution of what the paper leaves open,
//! or an addition), and how to read and write it. [`TrackerConfig::set`],
//! [`TrackerConfig::validate`], the `llnf-track config` listing and the unknown-field error
//! all come from this one table, so a field cannot be settable but unchecked, or checked
//! under another name than the one a user types.

use super::TrackerConfig;
use crate::model::sampling::SamplingMode;

pub use super::table::FIELDS;

/// A field's type and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// An integer in `min..=max`.
    Int(i64, i64),
    /// A finite number in `min..=max`.
    Float(f64, f64),
    /// `0`/`1`, `false`/`true`, `off`/`on`.
    Bool,
    /// One of the names (stored as its index).
    Choice(&'static [&'static str]),
}

impl Kind {
    /// `an integer in 0..=15`, `a number in 0..=1`, …
    pub fn describe(&self) -> String {
        match self {
            Kind::Int(a, b) => format!("an integer in {a}..={b}"),
            Kind::Float(a, b) => format!("a number in {}..={}", num(*a), num(*b)),
            Kind::Bool => "0 or 1 (false/true, off/on)".into(),
            Kind::Choice(c) => format!("one of {}", c.join(", ")),
        }
    }

    /// The range column of the listing.
    pub fn range(&self) -> String {
        match self {
            Kind::Int(a, b) => format!("{a}..={b}"),
            Kind::Float(a, b) => format!("{}..={}", num(*a), num(*b)),
            Kind::Bool => "0|1".into(),
            Kind::Choice(c) => c.join("|"),
        }
    }

    fn contains(&self, v: f64) -> bool {
        match *self {
            Kind::Int(a, b) => v.fract() == 0.0 && v >= a as f64 && v <= b as f64,
            Kind::Float(a, b) => v.is_finite() && v >= a && v <= b,
            Kind::Bool => v == 0.0 || v == 1.0,
            Kind::Choice(c) => v.fract() == 0.0 && v >= 0.0 && (v as usize) < c.len(),
        }
    }

    fn parse(&self, s: &str) -> Option<f64> {
        let s = s.trim();
        match self {
            Kind::Int(..) => s.parse::<i64>().ok().map(|v| v as f64),
            Kind::Float(..) => s.parse::<f64>().ok(),
            Kind::Bool => match s {
                "1" | "true" | "on" | "yes" => Some(1.0),
                "0" | "false" | "off" | "no" => Some(0.0),
                _ => None,
            },
            Kind::Choice(c) => c.iter().position(|n| *n == s).map(|i| i as f64),
        }
    }

    /// The value as a user writes it.
    pub fn show(&self, v: f64) -> String {
        match self {
            Kind::Int(..) => format!("{}", v as i64),
            Kind::Float(..) => num(v),
            Kind::Bool => (if v != 0.0 { "1" } else { "0" }).into(),
            Kind::Choice(c) => c.get(v as usize).unwrap_or(&"?").to_string(),
        }
    }
}

fn num(v: f64) -> String {
    if v == f64::MAX {
        "inf".into()
    } else {
        // shortest form that reads back as the f32 the config holds
        let s = format!("{}", v as f32);
        if s.contains('e') { format!("{v:e}") } else { s }
    }
}

/// Where a field's value in the paper preset comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Origin {
    /// The paper gives it (its value in the paper preset is the paper's).
    Paper,
    /// The paper leaves it open; resolved as `docs/method.md` says in this section.
    Resolved(&'static str),
    /// Not in the paper: an addition, off (or inert) in the paper preset.
    Added,
}

impl Origin {
    pub fn describe(&self) -> String {
        match self {
            Origin::Paper => "paper".into(),
            Origin::Resolved(s) => format!("resolved (see docs/method.md {s})"),
            Origin::Added => "added".into(),
        }
    }
}

/// One field of [`TrackerConfig`].
pub struct Field {
    /// The `--set` name.
    pub name: &'static str,
    /// The pipeline stage it belongs to.
    pub stage: &'static str,
    pub kind: Kind,
    pub unit: &'static str,
    pub origin: Origin,
    pub help: &'static str,
    /// Read, as a number (a choice's index, a bool's 0/1).
    pub get: fn(&TrackerConfig) -> f64,
    /// Write a value already checked against `kind`.
    pub put: fn(&mut TrackerConfig, f64),
}

/// One [`Field`] of the table (its accessors as closures over the config `c`).
macro_rules! entry {
    ($name:literal, $stage:literal, $kind:expr, $unit:literal, $origin:expr, $help:literal,
     |$c:ident| $get:expr, |$m:ident, $v:ident| $put:expr) => {
        Field {
            name: $name,
            stage: $stage,
            kind: $kind,
            unit: $unit,
            origin: $origin,
            help: $help,
            get: |$c: &TrackerConfig| ($get) as f64,
            put: |$m: &mut TrackerConfig, $v: f64| {
                $put;
            },
        }
    };
}
pub(super) use entry;

/// The field called `name`.
pub fn field(name: &str) -> Option<&'static Field> {
    FIELDS.iter().find(|f| f.name == name)
}

/// The names of every field, for error messages.
pub fn names() -> String {
    FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
}

/// `--set name=value`: parse, check, write. The error reads like
/// `--set radius=-1: must be an integer in 0..=15`; an unknown name, like
/// `--set radiuss=3: unknown field "radiuss"; did you mean "radius"?` (every field is listed
/// only when no name is close; a field an earlier version had says it was removed).
pub fn set(cfg: &mut TrackerConfig, name: &str, value: &str) -> Result<(), String> {
    let f = field(name.trim()).ok_or_else(|| {
        let name = name.trim();
        if let Some((_, why)) = REMOVED.iter().find(|(n, _)| *n == name) {
            return format!(
                "--set {name}={value}: the field {name:?} was removed ({why}); leave it out"
            );
        }
        match suggest(name).as_slice() {
            [] => format!(
                "--set {name}={value}: unknown field {name:?}; the fields are: {}",
                names()
            ),
            close => {
                let quoted: Vec<String> = close.iter().map(|c| format!("{c:?}")).collect();
                format!(
                    "--set {name}={value}: unknown field {name:?}; did you mean {}?",
                    quoted.join(" or ")
                )
            }
        }
    })?;
    let v = f
        .kind
        .parse(value)
        .filter(|v| f.kind.contains(*v))
        .ok_or_else(|| format!("--set {name}={value}: must be {}", f.kind.describe()))?;
    (f.put)(cfg, v);
    Ok(())
}

/// Fields an earlier version had, and what became of them: a saved command that still sets
/// one is told so, not offered a near name.
const REMOVED: &[(&str, &str)] = &[
    ("colour_norm", COLOUR_NORM),
    ("colour_band_mean", COLOUR_NORM),
    ("colour_band_gain", COLOUR_NORM),
    ("recheck_ratio", RECHECK),
    ("recheck_interval", RECHECK),
    ("recheck_margin", RECHECK),
    ("recheck_accept", RECHECK),
    ("refresh_interval", REFRESH),
    ("refresh_share", REFRESH),
    ("refresh_min_ratio", REFRESH),
    (
        "area_gamma",
        "the search's area factor is gone; both presets had it at 0",
    ),
    (
        "centroid_size_clamp",
        "the centroid estimator's size is always its object samples'; the paper preset had it off",
    ),
    ("weight_rgb", FEATURE_WEIGHTS),
    ("weight_h", FEATURE_WEIGHTS),
    ("weight_s", FEATURE_WEIGHTS),
    ("weight_v", FEATURE_WEIGHTS),
    (
        "predictor_coast",
        "an unobserved frame holds the swarm's last state; both presets had no coast",
    ),
];

const FEATURE_WEIGHTS: &str =
    "the rules weigh every feature alike; both presets had every weight at 1";
const COLOUR_NORM: &str = "the per-frame colour correction is no longer part of the tracker";
const RECHECK: &str = "the re-check of a track found again is no longer part of the tracker";
const REFRESH: &str = "the model refresh is no longer part of the tracker";

/// The field names nearest to `name` in edit distance (insertions, deletions,
/// substitutions and swaps of neighbours), if any is within about a third of its length.
pub fn suggest(name: &str) -> Vec<&'static str> {
    let limit = (name.chars().count() / 3).max(1);
    let scored: Vec<(usize, &'static str)> = FIELDS
        .iter()
        .map(|f| (edit_distance(name, f.name), f.name))
        .filter(|&(d, _)| d <= limit)
        .collect();
    let best = scored.iter().map(|&(d, _)| d).min();
    scored
        .into_iter()
        .filter(|&(d, _)| Some(d) == best)
        .map(|(_, n)| n)
        .collect()
}

/// Optimal-string-alignment distance: the fewest insertions, deletions, substitutions and
/// swaps of two neighbouring characters that turn `a` into `b`.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 || j == 0 {
                i + j
            } else {
                let sub = d[(i - 1) * w + j - 1] + usize::from(a[i - 1] != b[j - 1]);
                let mut v = sub.min(d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    v = v.min(d[(i - 2) * w + j - 2] + 1);
                }
                v
            };
        }
    }
    d[a.len() * w + b.len()]
}

/// Every field in its range, then the checks that tie fields together.
pub fn validate(cfg: &TrackerConfig) -> Result<(), String> {
    for f in FIELDS {
        let v = (f.get)(cfg);
        if !f.kind.contains(v) {
            return Err(format!(
                "{} = {}: must be {}",
                f.name,
                f.kind.show(v),
                f.kind.describe()
            ));
        }
    }
    let odd = |n: usize, name: &str| {
        if n % 2 == 1 {
            Ok(())
        } else {
            Err(format!("{name} = {n}: must be odd"))
        }
    };
    odd(cfg.search.scale_steps, "scale_steps")?;
    odd(cfg.cf.scale_steps, "cf_scale_steps")?;
    if cfg.cf.scale_samples != 0 {
        odd(cfg.cf.scale_samples, "cf_scale_samples")?;
    }
    if cfg.clustering.clusters > cfg.clustering.init_samples {
        return Err(format!(
            "clusters = {} must not exceed init_samples = {}",
            cfg.clustering.clusters, cfg.clustering.init_samples
        ));
    }
    if let SamplingMode::Balanced { factor, .. } = cfg.clustering.sampling {
        if factor < 1.2 {
            return Err(format!(
                "sampling_factor = {factor}: must be at least 1.2 when sampling_inside > 0"
            ));
        }
    }
    let s = cfg.predictor.max_scale_step;
    if s != 0.0 && s < 1.0 {
        return Err(format!(
            "predictor_max_scale_step = {s}: must be 0 (off) or at least 1"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;

    /// Values outside a field's range, as a user might type them.
    fn bad_values(k: &Kind) -> Vec<String> {
        match *k {
            Kind::Int(a, b) => {
                let mut v = vec![format!("{}.5", a), "x".into()];
                v.extend(a.checked_sub(1).map(|x| x.to_string()));
                v.extend(b.checked_add(1).map(|x| x.to_string()));
                v
            }
            Kind::Float(a, b) => vec![
                format!("{}", a - 1.0),
                format!("{}", b * 2.0 + 1.0),
                "nan".into(),
                "inf".into(),
            ],
            Kind::Bool => vec!["2".into(), "maybe".into()],
            Kind::Choice(_) => vec!["nope".into(), "7".into()],
        }
    }

    #[test]
    fn every_field_is_checked_by_set_and_by_validate() {
        for preset in [Preset::Paper, Preset::Default] {
            let base = TrackerConfig::preset(preset);
            validate(&base).unwrap();
            for f in FIELDS {
                // set refuses every out-of-range value with one line naming flag and range
                for v in bad_values(&f.kind) {
                    let mut c = base.clone();
                    let e = set(&mut c, f.name, &v).unwrap_err();
                    assert_eq!(
                        e,
                        format!("--set {}={v}: must be {}", f.name, f.kind.describe())
                    );
                    assert_eq!(c, base, "{}: a refused value changed the config", f.name);
                }
                // the value the preset has reads back through set unchanged
                let mut c = base.clone();
                let shown = f.kind.show((f.get)(&base));
                set(&mut c, f.name, &shown).unwrap_or_else(|e| panic!("{}: {e}", f.name));
                assert_eq!(
                    (f.get)(&c),
                    (f.get)(&base),
                    "{}: {shown} does not read back",
                    f.name
                );
                // a value written past set is caught by validate, naming the field (unless
                // the field's type cannot hold it: then it must read back in range)
                let beyond = match f.kind {
                    Kind::Int(_, b) => b as f64 + 1.0,
                    Kind::Float(_, b) => b * 2.0 + 1.0,
                    Kind::Bool | Kind::Choice(_) => continue,
                };
                let mut c = base.clone();
                (f.put)(&mut c, beyond);
                match validate(&c) {
                    Err(e) => assert!(e.starts_with(&format!("{} = ", f.name)), "{}: {e}", f.name),
                    Ok(()) => assert!(f.kind.contains((f.get)(&c)), "{}", f.name),
                }
            }
        }
    }

    #[test]
    fn names_are_unique_and_unknown_names_list_them() {
        let mut n: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        n.sort();
        let len = n.len();
        n.dedup();
        assert_eq!(n.len(), len, "duplicate field names");
        let mut c = TrackerConfig::default();
        let e = set(&mut c, "radiuss", "3").unwrap_err();
        assert_eq!(
            e,
            r#"--set radiuss=3: unknown field "radiuss"; did you mean "radius"?"#
        );
        let e = set(&mut c, "raduis", "2").unwrap_err();
        assert!(e.ends_with(r#"did you mean "radius"?"#), "{e}");
        // equally near names are all offered
        assert_eq!(suggest("pso_cx"), ["pso_c1", "pso_c2"]);
        // a field an earlier version had is named as removed, whatever is near it
        let e = set(&mut c, "colour_norm", "off").unwrap_err();
        assert_eq!(
            e,
            "--set colour_norm=off: the field \"colour_norm\" was removed (the per-frame \
             colour correction is no longer part of the tracker); leave it out"
        );
        assert!(REMOVED.iter().all(|(n, _)| field(n).is_none()));
        // nothing near: every field is listed
        let e = set(&mut c, "zzzz", "1").unwrap_err();
        assert!(e.contains("the fields are: seed, radius,"), "{e}");
        assert_eq!(c, TrackerConfig::default());
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("ab", "ba"), 1);
    }

    #[test]
    fn cross_field_checks() {
        let mut c = TrackerConfig::default();
        set(&mut c, "scale_steps", "4").unwrap();
        assert_eq!(validate(&c).unwrap_err(), "scale_steps = 4: must be odd");
        let mut c = TrackerConfig::default();
        set(&mut c, "init_samples", "20").unwrap();
        assert!(
            validate(&c)
                .unwrap_err()
                .starts_with("clusters = 32 must not exceed")
        );
    }
}
