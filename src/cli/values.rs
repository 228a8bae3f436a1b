//! Values of `eval`'s flags that are more than a library type: the protocols of
//! `--protocol` and the seed lists and ranges of `--seed`.

/// An evaluation protocol of OTB (Wu, Lim, Yang, CVPR 2013).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, clap::ValueEnum)]
pub enum Protocol {
    /// One-pass evaluation: one run from the first frame's ground-truth box.
    Ope,
    /// Temporal robustness: 20 runs from the start frames of OTB's splitSeqTRE.m.
    Tre,
    /// Spatial robustness: 12 runs from a shifted or scaled first box.
    Sre,
}

impl Protocol {
    /// `ope`, `tre`, `sre`: the flag's value, the JSON key and the file-name prefix.
    pub fn key(self) -> &'static str {
        match self {
            Protocol::Ope => "ope",
            Protocol::Tre => "tre",
            Protocol::Sre => "sre",
        }
    }
}

/// The seeds of `eval --seed` (a list of seeds and ranges `A-B`, expanded in order).
#[derive(Clone, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

impl std::fmt::Debug for Seeds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::ops::Deref for Seeds {
    type Target = Vec<u64>;
    fn deref(&self) -> &Vec<u64> {
        &self.0
    }
}

impl<'a> IntoIterator for &'a Seeds {
    type Item = &'a u64;
    type IntoIter = std::slice::Iter<'a, u64>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The most seeds one `--seed` may give (a range typed with a digit too many would
/// otherwise ask for billions of runs).
pub const MAX_SEEDS: u64 = 10_000;

/// `--seed`: comma-separated seeds and inclusive ranges `A-B` (A ≤ B), e.g. `0-9` or
/// `0-2,5`; a seed given twice is an error (its runs would share their files).
pub fn parse_seeds(s: &str) -> Result<Seeds, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| format!("{t:?} is not a seed (a whole number >= 0)"))
    };
    let mut out: Vec<u64> = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        if part.is_empty() {
            return Err("an empty item: expected seeds and ranges like 0-9 or 0-2,5".into());
        }
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (num(a)?, num(b)?),
            None => (num(part)?, num(part)?),
        };
        if lo > hi {
            return Err(format!("the range {part} runs backwards: write {hi}-{lo}"));
        }
        if hi - lo >= MAX_SEEDS || out.len() as u64 + (hi - lo + 1) > MAX_SEEDS {
            return Err(format!("more than {MAX_SEEDS} seeds"));
        }
        for v in lo..=hi {
            if out.contains(&v) {
                return Err(format!("seed {v} is given twice"));
            }
            out.push(v);
        }
    }
    Ok(Seeds(out))
}
