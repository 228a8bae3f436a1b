//! `llnf_track._native`: the Python face of llnf-track (PyO3 + numpy). The Python package
//! (`python/llnf_track/`) re-exports it and adds `track()` over iterables and the got10k
//! adapter. Boxes are OpenCV's: `(x, y, w, h)`, top-left corner in **0-based** pixels.
//!
//! Every call that tracks releases the GIL, so trackers in several Python threads run in
//! parallel. Errors are Python exceptions: `ValueError` for bad input (a frame of the wrong
//! dtype, shape, size or layout, a box outside the frame, an unknown or out-of-range
//! field), `RuntimeError` for a GPU failure or a call out of order.

use llnf_track::config::{Preset, TrackerConfig, fields::FIELDS};
use llnf_track::eval::runner::{self, RunOptions};
use llnf_track::evaluator::{self, Backend};
use llnf_track::multi::{self, MultiBackend, TargetSpec};
use llnf_track::{BBox, Error, Frame, Track};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::time::Instant;

type PyBox = (f64, f64, f64, f64);

/// The library's error as a Python exception.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Gpu(_) | Error::Internal(_) | Error::Api(_) | Error::NotInitialised => {
            PyRuntimeError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

#[derive(Clone, Copy, PartialEq)]
enum Order {
    Rgb,
    Bgr,
}

fn order(s: &str) -> PyResult<Order> {
    match s.to_ascii_lowercase().as_str() {
        "rgb" => Ok(Order::Rgb),
        "bgr" => Ok(Order::Bgr),
        _ => Err(value_err(format!(
            "channel_order={s:?}: expected \"rgb\" (numpy/PIL frames) or \"bgr\" (OpenCV frames)"
        ))),
    }
}

/// A backend by the library's names (any case).
fn backend(s: &str) -> PyResult<Backend> {
    s.to_ascii_lowercase().parse().map_err(|_| {
        value_err(format!(
            "backend={s:?}: expected \"auto\" (a hardware GPU if there is one, else the CPU), \"cpu\" or \"gpu\""
        ))
    })
}

/// A configuration from a preset name, a seed and `name=value` overrides (any field of
/// `llnf_track.config()`; numbers, booleans and choice names as Python values).
fn make_config(
    preset: &str,
    seed: u64,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<TrackerConfig> {
    let p: Preset = preset
        .to_ascii_lowercase()
        .parse()
        .map_err(|e| value_err(format!("preset={preset:?}: {e}")))?;
    let mut cfg = TrackerConfig::preset(p);
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let text = if let Ok(b) = v.extract::<bool>() {
                (if b { "1" } else { "0" }).to_string()
            } else {
                v.str()?.to_string()
            };
            cfg.set(&name, &text).map_err(py_err)?;
        }
    }
    if seed > i64::MAX as u64 {
        return Err(value_err(format!(
            "seed={seed}: must be in 0..={}",
            i64::MAX
        )));
    }
    cfg.seed = seed;
    cfg.validate().map_err(py_err)?;
    Ok(cfg)
}

fn to_bbox(b: PyBox, what: &str) -> PyResult<BBox> {
    let v = [b.0, b.1, b.2, b.3];
    if v.iter().any(|x| !x.is_finite()) || b.2 <= 0.0 || b.3 <= 0.0 {
        return Err(value_err(format!(
            "{what} {b:?}: expected (x, y, w, h) in 0-based pixels with a positive width and height"
        )));
    }
    Ok(BBox::new(b.0 as f32, b.1 as f32, b.2 as f32, b.3 as f32))
}

fn from_bbox(b: &BBox) -> PyBox {
    (b.x as f64, b.y as f64, b.w as f64, b.h as f64)
}

/// A frame's pixels as the tracker reads them: borrowed from the numpy buffer (no copy by
/// numpy), checked, and written in one pass into `out` (the tracker's own buffer, reused:
/// no allocation per frame), swapping channels for BGR, dropping alpha, spreading grey.
struct View<'a> {
    data: &'a [u8],
    width: u32,
    height: u32,
    channels: usize,
}

/// The frame's array, checked (dtype, shape, size), borrowed read-only, and its H×W×C.
fn frame_array<'py>(
    arr: &Bound<'py, PyAny>,
) -> PyResult<(numpy::PyReadonlyArrayDyn<'py, u8>, (u32, u32, usize))> {
    let expected = "expected an H×W×3 (RGB/BGR), H×W×4 (RGBA/BGRA) or H×W (grey) uint8 array";
    let Ok(untyped) = arr.cast::<PyUntypedArray>() else {
        let t = arr
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        return Err(value_err(format!("frame: {expected}, got a {t}")));
    };
    let shape = untyped.shape().to_vec();
    let dtype = untyped
        .dtype()
        .str()
        .map(|s| s.to_string())
        .unwrap_or_default();
    let Ok(typed) = arr.cast::<numpy::PyArrayDyn<u8>>() else {
        return Err(value_err(format!(
            "frame: {expected}, got dtype {dtype} (convert with frame.astype(np.uint8))"
        )));
    };
    let (h, w, c) = match shape.as_slice() {
        [h, w] => (*h, *w, 1),
        [h, w, c] if *c == 3 || *c == 4 => (*h, *w, *c),
        [h, w, 1] => (*h, *w, 1),
        _ => {
            return Err(value_err(format!("frame: {expected}, got shape {shape:?}")));
        }
    };
    if h == 0 || w == 0 || h > 16384 || w > 16384 {
        return Err(value_err(format!(
            "frame: shape {shape:?}: each side must be 1..=16384 pixels"
        )));
    }
    let ro = typed
        .try_readonly()
        .map_err(|e| value_err(format!("frame: {e}")))?;
    Ok((ro, (w as u32, h as u32, c)))
}

/// The pixels of a checked frame array, read in place (C-contiguous only).
fn view<'a>(
    ro: &'a numpy::PyReadonlyArrayDyn<'_, u8>,
    dims: (u32, u32, usize),
) -> PyResult<View<'a>> {
    let data = ro.as_slice().map_err(|_| {
        value_err(
            "frame: the array is not C-contiguous (a slice or a view with strides): pass np.ascontiguousarray(frame)",
        )
    })?;
    Ok(View {
        data,
        width: dims.0,
        height: dims.1,
        channels: dims.2,
    })
}

impl View<'_> {
    fn write_into(&self, ord: Order, out: &mut Frame) {
        out.width = self.width;
        out.height = self.height;
        let c = self.channels;
        if c == 3 && ord == Order::Rgb {
            out.rgb.clear();
            out.rgb.extend_from_slice(self.data);
            return;
        }
        // one pass over the pixels into the reused buffer (sized once, no allocation after)
        out.rgb
            .resize(self.width as usize * self.height as usize * 3, 0);
        let dst = out.rgb.chunks_exact_mut(3);
        match (c, ord) {
            (1, _) => dst.zip(self.data).for_each(|(d, &g)| d.fill(g)),
            (_, Order::Rgb) => dst
                .zip(self.data.chunks_exact(c))
                .for_each(|(d, s)| d.copy_from_slice(&s[..3])),
            (_, Order::Bgr) => dst.zip(self.data.chunks_exact(c)).for_each(|(d, s)| {
                d[0] = s[2];
                d[1] = s[1];
                d[2] = s[0];
            }),
        }
    }
}

/// A single-object tracker with OpenCV's interface. Boxes are ``(x, y, w, h)`` with the
/// top-left corner in **0-based** pixels (OpenCV's convention; the command line and OTB
/// files are 1-based).
///
/// ``Tracker(preset="default", backend="auto", seed=0, channel_order="rgb", **overrides)``:
/// ``overrides`` are configuration fields (``llnf_track.config()`` lists them), e.g.
/// ``Tracker(threshold=0.6)``. ``channel_order="bgr"`` for frames from ``cv2``.
/// Frames are H×W×3 (RGB or BGR), H×W×4 (alpha ignored) or H×W (grey) ``uint8`` arrays,
/// C-contiguous, all of the first frame's size.
#[pyclass(module = "llnf_track._native")]
struct Tracker {
    cfg: TrackerConfig,
    backend: Backend,
    order: Order,
    inner: Option<llnf_track::Tracker>,
    frame: Frame,
    last: Option<Track>,
    update_secs: f64,
    updates: usize,
}

#[pymethods]
impl Tracker {
    #[new]
    #[pyo3(signature = (preset = "default", backend = "auto", seed = 0, channel_order = "rgb", **overrides))]
    fn new(
        preset: &str,
        backend: &str,
        seed: u64,
        channel_order: &str,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Ok(Tracker {
            cfg: make_config(preset, seed, overrides)?,
            backend: self::backend(backend)?,
            order: order(channel_order)?,
            inner: None,
            frame: Frame {
                width: 0,
                height: 0,
                rgb: Vec::new(),
            },
            last: None,
            update_secs: 0.0,
            updates: 0,
        })
    }

    /// Learn the target from ``frame`` and its box ``(x, y, w, h)`` (0-based pixels). A box
    /// partly outside the frame is clipped; one wholly outside, or of zero or negative size,
    /// raises ``ValueError``. Starts the tracker afresh when called again.
    fn init(&mut self, py: Python<'_>, frame: &Bound<'_, PyAny>, bbox: PyBox) -> PyResult<()> {
        let b = to_bbox(bbox, "box")?;
        let (ro, dims) = frame_array(frame)?;
        let v = view(&ro, dims)?;
        let (cfg, be, ord) = (self.cfg.clone(), self.backend, self.order);
        let buf = &mut self.frame;
        let tracker = py.detach(|| {
            v.write_into(ord, buf);
            let eval = evaluator::create(be, true)?;
            let mut t = llnf_track::Tracker::with_evaluator(cfg, eval)?;
            t.init(buf, b)?;
            Ok::<_, Error>(t)
        });
        let t = tracker.map_err(py_err)?;
        self.last = Some(Track {
            bbox: b.clip_to(self.frame.width, self.frame.height),
            found: true,
            score: t.first_score(),
        });
        self.inner = Some(t);
        Ok(())
    }

    /// Track the target into ``frame``: ``(ok, (x, y, w, h))`` as OpenCV's trackers return
    /// it; ``ok`` is False while the target is lost (the box is then the held estimate).
    /// ``score`` and ``found`` tell more after each call.
    fn update(&mut self, py: Python<'_>, frame: &Bound<'_, PyAny>) -> PyResult<(bool, PyBox)> {
        let Some(t) = self.inner.as_mut() else {
            return Err(PyRuntimeError::new_err(
                "Tracker.update() before init(frame, box)",
            ));
        };
        let (ro, dims) = frame_array(frame)?;
        let v = view(&ro, dims)?;
        if (v.width, v.height) != (self.frame.width, self.frame.height) {
            return Err(value_err(format!(
                "frame: {}x{} (W×H), but the tracker was initialised on {}x{}: every frame must have the first one's size",
                v.width, v.height, self.frame.width, self.frame.height
            )));
        }
        let ord = self.order;
        let buf = &mut self.frame;
        let (r, secs) = py.detach(|| {
            v.write_into(ord, buf);
            let t0 = Instant::now();
            let r = t.update(buf);
            (r, t0.elapsed().as_secs_f64())
        });
        let tr = r.map_err(py_err)?;
        self.update_secs += secs;
        self.updates += 1;
        self.last = Some(tr);
        Ok((tr.found, from_bbox(&tr.bbox)))
    }

    /// The confidence of the last ``init``/``update`` (comparable within a run).
    #[getter]
    fn score(&self) -> Option<f32> {
        self.last.map(|t| t.score)
    }

    /// Whether the target was found in the last frame.
    #[getter]
    fn found(&self) -> Option<bool> {
        self.last.map(|t| t.found)
    }

    /// The last box ``(x, y, w, h)``, 0-based.
    #[getter]
    fn bbox(&self) -> Option<PyBox> {
        self.last.map(|t| from_bbox(&t.bbox))
    }

    /// What runs the hot path: ``"cpu"`` or ``"gpu"`` (after ``init``; before it, the
    /// backend asked for).
    #[getter]
    fn backend(&self) -> String {
        match &self.inner {
            Some(t) => t.backend_name().to_string(),
            None => self.backend.to_string(),
        }
    }

    /// The GPU adapter's name, or None on the CPU.
    #[getter]
    fn adapter(&self) -> Option<String> {
        self.inner.as_ref().and_then(|t| t.adapter())
    }

    /// Seconds spent inside the Rust ``update`` so far (the rest of a Python ``update``'s
    /// time is the call and the frame's conversion).
    #[getter]
    fn update_seconds(&self) -> f64 {
        self.update_secs
    }

    /// ``update`` calls so far.
    #[getter]
    fn updates(&self) -> usize {
        self.updates
    }

    fn __repr__(&self) -> String {
        format!(
            "llnf_track.Tracker(preset={:?}, backend={:?}, seed={})",
            self.cfg.preset.to_string(),
            self.backend(),
            self.cfg.seed
        )
    }
}

/// Many targets in one video, each with its own tracker and seed (derived from ``seed`` and
/// its id), one evaluator for all (on a GPU, one dispatch per frame).
///
/// ``MultiTracker(targets, preset="default", backend="auto", seed=0, threads=0,
/// channel_order="rgb", **overrides)``: ``targets`` is a list of ``(id, frame, (x, y, w,
/// h))`` with ``frame`` the 0-based index of the frame the target starts on and the box in
/// 0-based pixels; ``threads=0`` uses every core.
#[pyclass(module = "llnf_track._native")]
struct MultiTracker {
    inner: llnf_track::MultiTracker,
    order: Order,
    frame: Frame,
}

#[pymethods]
impl MultiTracker {
    #[new]
    #[pyo3(signature = (targets, preset = "default", backend = "auto", seed = 0, threads = 0, channel_order = "rgb", **overrides))]
    fn new(
        targets: Vec<(u32, usize, PyBox)>,
        preset: &str,
        backend: &str,
        seed: u64,
        threads: usize,
        channel_order: &str,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = make_config(preset, seed, overrides)?;
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let mut specs = Vec::with_capacity(targets.len());
        // a repeated id named by the list's indices (the library's error says "line", as
        // for the command line's --targets file)
        let mut seen = std::collections::HashMap::new();
        for (i, (id, start, b)) in targets.into_iter().enumerate() {
            if let Some(j) = seen.insert(id, i) {
                return Err(value_err(format!(
                    "targets[{i}]: id {id} is already used by targets[{j}]"
                )));
            }
            specs.push(TargetSpec {
                id,
                start,
                bbox: to_bbox(b, &format!("targets[{i}] box"))?,
                line: i + 1,
            });
        }
        let be = MultiBackend::create(self::backend(backend)?, threads, true).map_err(py_err)?;
        Ok(MultiTracker {
            inner: llnf_track::MultiTracker::new(cfg, specs, be).map_err(py_err)?,
            order: order(channel_order)?,
            frame: Frame {
                width: 0,
                height: 0,
                rgb: Vec::new(),
            },
        })
    }

    /// Track every target into the next frame: a list of ``(id, found, (x, y, w, h),
    /// score)`` for the targets started so far (those starting on this frame included).
    fn step(
        &mut self,
        py: Python<'_>,
        frame: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<(u32, bool, PyBox, f32)>> {
        let (ro, dims) = frame_array(frame)?;
        let v = view(&ro, dims)?;
        let ord = self.order;
        let (buf, mt) = (&mut self.frame, &mut self.inner);
        let r = py.detach(|| {
            v.write_into(ord, buf);
            mt.step(buf).map(|t| {
                t.iter()
                    .map(|t| (t.id, t.track.found, from_bbox(&t.track.bbox), t.track.score))
                    .collect()
            })
        });
        r.map_err(py_err)
    }

    /// Targets that could not start (e.g. a box outside the frame): ``(id, frame, message)``.
    #[getter]
    fn failures(&self) -> Vec<(u32, usize, String)> {
        self.inner
            .failures()
            .iter()
            .map(|f| (f.spec.id, f.frame, f.error.to_string()))
            .collect()
    }

    /// ``"cpu"`` or ``"gpu"``.
    #[getter]
    fn backend(&self) -> &'static str {
        self.inner.backend_name()
    }

    /// The GPU adapter's name, or None.
    #[getter]
    fn adapter(&self) -> Option<String> {
        self.inner.adapter()
    }
}

/// Track a whole sequence from a path: a sequence folder (OTB, GOT-10k or BoBoT; ``init``
/// defaults to its first ground-truth box), a ``.y4m`` file or a video file (through
/// ffmpeg), frames decoded ahead on a thread. Returns ``(boxes, found, scores)``: N×4
/// float64 0-based boxes, N bools, N float32 confidences.
#[pyfunction]
#[pyo3(signature = (path, init = None, preset = "default", backend = "auto", seed = 0, **overrides))]
fn track_path<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    init: Option<PyBox>,
    preset: &str,
    backend: &str,
    seed: u64,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let cfg = make_config(preset, seed, overrides)?;
    let be = self::backend(backend)?;
    let init = init.map(|b| to_bbox(b, "init")).transpose()?;
    let res = py.detach(|| {
        let (seq, source) = runner::open_input(&path, None)?;
        let init = match init {
            Some(b) => b,
            None => seq.groundtruth.first().copied().flatten().ok_or_else(|| {
                Error::Input(format!(
                    "{}: no first ground-truth box; give init=(x, y, w, h)",
                    path.display()
                ))
            })?,
        };
        let opts = RunOptions {
            backend: be,
            strict: false,
            quiet: true,
        };
        runner::run(&cfg, init, source, opts, |_| {})
    });
    let res = res.map_err(py_err)?;
    let n = res.tracks.len();
    let flat: Vec<f64> = res
        .tracks
        .iter()
        .flat_map(|t| {
            let b = from_bbox(&t.bbox);
            [b.0, b.1, b.2, b.3]
        })
        .collect();
    let boxes = PyArray1::from_vec(py, flat).reshape([n, 4])?;
    let found = PyArray1::from_vec(py, res.tracks.iter().map(|t| t.found).collect());
    let scores = PyArray1::from_vec(py, res.tracks.iter().map(|t| t.score).collect());
    PyTuple::new(py, [boxes.into_any(), found.into_any(), scores.into_any()])
}

/// A preset's configuration fields: ``{name: {"value", "stage", "range", "unit",
/// "origin", "help"}}``, with any ``overrides`` applied (checked as ``Tracker`` does).
#[pyfunction]
#[pyo3(signature = (preset = "default", **overrides))]
fn config<'py>(
    py: Python<'py>,
    preset: &str,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    use llnf_track::config::fields::Kind;
    let cfg = make_config(preset, 0, overrides)?;
    let out = PyDict::new(py);
    for f in FIELDS {
        let v = (f.get)(&cfg);
        let d = PyDict::new(py);
        match f.kind {
            Kind::Int(..) => d.set_item("value", v as i64)?,
            Kind::Float(..) => d.set_item("value", v as f32 as f64)?,
            Kind::Bool => d.set_item("value", v != 0.0)?,
            Kind::Choice(_) => d.set_item("value", f.kind.show(v))?,
        }
        d.set_item("stage", f.stage)?;
        d.set_item("range", f.kind.range())?;
        d.set_item("unit", f.unit)?;
        d.set_item("origin", f.origin.describe())?;
        d.set_item("help", f.help)?;
        out.set_item(f.name, d)?;
    }
    Ok(out)
}

/// A frame file (JPEG or PNG) decoded as the command line decodes it: an H×W×3 RGB uint8
/// array (the same pixels, so the same boxes as ``llnf-track``).
#[pyfunction]
fn load_frame<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    let f = py.detach(|| Frame::load(&path)).map_err(py_err)?;
    let (h, w) = (f.height as usize, f.width as usize);
    PyArray1::from_vec(py, f.rgb).reshape([h, w, 3])
}

/// The seed target ``id`` gets in a ``MultiTracker`` (or ``track --targets``) run with seed
/// ``seed``: a ``Tracker(seed=...)`` with it gives the same boxes alone.
#[pyfunction]
fn derive_seed(seed: u64, id: u32) -> u64 {
    multi::derive_seed(seed, id)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Tracker>()?;
    m.add_class::<MultiTracker>()?;
    m.add_function(wrap_pyfunction!(track_path, m)?)?;
    m.add_function(wrap_pyfunction!(config, m)?)?;
    m.add_function(wrap_pyfunction!(load_frame, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    Ok(())
}
