//! What the tracker returns: a [`Track`] per frame, and what `init` learnt ([`InitInfo`]).

use crate::geometry::BBox;

/// The result of one `update`: "not found" is a result, not an error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Track {
    /// The box (held at the last estimate while the target is lost).
    pub bbox: BBox,
    /// Whether the target was found in this frame: with the correlation filters, also a
    /// lost frame whose box (held, or following the peak) still has the fused peak on it
    /// with the filter at `cf_found_near` of its reference and some LLNF contrast (the track
    /// stays lost inside: nothing learns, and the loss ends as it would).
    pub found: bool,
    /// Confidence: with the correlation filters the weaker of the filter's peak over its
    /// reference and the LLNF contrast over the first frame's (`cf_ref_frames = 0`: the
    /// fused peak), else the inside-vs-ring contrast (search estimator) or the share of
    /// object samples (centroid estimator).
    pub score: f32,
}

/// What `init` learnt, for reports.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct InitInfo {
    /// Rules in the LLNF (non-empty clusters).
    pub rules: usize,
    /// Share of the initial samples inside the box.
    pub inside_share: f32,
    /// Contrast of the first frame at the given box (search estimator).
    pub init_score: f32,
    /// Milliseconds spent on features, clustering, the rest.
    pub features_ms: f64,
    pub cluster_ms: f64,
    pub total_ms: f64,
}
