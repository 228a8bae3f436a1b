//! `llnf-track config`: the fields of a preset, from the one description in
//! `llnf_track::config::fields`.

use anyhow::{Context, Result};
use llnf_track::config::TrackerConfig;
use serde_json::json;
use std::io::Write;

pub(super) fn config_cmd(a: crate::cli::ConfigArgs) -> Result<i32> {
    use llnf_track::config::fields::FIELDS;
    let mut cfg = TrackerConfig::preset(a.preset);
    crate::cli::apply_sets(&mut cfg, &a.set)?;
    cfg.validate()?;
    let rows: Vec<[String; 7]> = FIELDS
        .iter()
        .map(|f| {
            [
                f.stage.to_string(),
                f.name.to_string(),
                f.kind.show((f.get)(&cfg)),
                f.kind.range(),
                f.unit.to_string(),
                f.origin.describe(),
                f.help.to_string(),
            ]
        })
        .collect();
    let mut out = std::io::stdout().lock();
    write_config(&mut out, &a, &rows).context("cannot write to stdout")?;
    Ok(0)
}

fn write_config(
    out: &mut impl Write,
    a: &crate::cli::ConfigArgs,
    rows: &[[String; 7]],
) -> std::io::Result<()> {
    if a.json {
        let fields: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({"stage": r[0], "name": r[1], "value": r[2], "range": r[3], "unit": r[4],
                       "origin": r[5], "help": r[6]})
            })
            .collect();
        let doc = json!({"preset": a.preset, "fields": fields});
        return writeln!(out, "{}", serde_json::to_string_pretty(&doc)?);
    }
    let width = |k: usize| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0);
    let w: Vec<usize> = (0..6).map(width).collect();
    writeln!(
        out,
        "preset {} (`--set FIELD=VALUE` takes the names below)",
        a.preset
    )?;
    let mut stage = "";
    for r in rows {
        if r[0] != stage {
            stage = &r[0];
            writeln!(out, "\n[{stage}]")?;
        }
        writeln!(
            out,
            "  {:<w1$}  {:<w2$}  {:<w3$}  {:<w4$}  {:<w5$}  {}",
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            r[6],
            w1 = w[1],
            w2 = w[2],
            w3 = w[3],
            w4 = w[4],
            w5 = w[5]
        )?;
    }
    Ok(())
}
