//! Every shader parses and validates with naga, without a GPU; the kernel and binding
//! tables the host builds its pipelines from agree with the WGSL source.

use llnf_track::evaluator::gpu::{Access, BINDINGS, COMMON_FILE, Count, KERNELS, shader_source};

fn module() -> naga::Module {
    let src = shader_source();
    naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("WGSL parse error:\n{}", e.emit_to_string(&src)))
}

fn validate(module: &naga::Module) -> naga::valid::ModuleInfo {
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(module)
    .unwrap_or_else(|e| panic!("WGSL validation error: {e:?}"))
}

/// The module validates; its entry points are exactly the table's kernels; each kernel's
/// text is its file's, and the module is the common prelude then the kernels.
#[test]
fn wgsl_module_validates_and_its_entry_points_are_the_kernel_table() {
    let module = module();
    validate(&module);
    let mut entries: Vec<&str> = module
        .entry_points
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    let mut table: Vec<&str> = KERNELS.iter().map(|k| k.entry).collect();
    entries.sort();
    table.sort();
    assert_eq!(
        entries, table,
        "entry points in the WGSL vs the kernel table"
    );
    for e in &module.entry_points {
        let wg = llnf_track::evaluator::gpu::WORKGROUP;
        assert_eq!(e.workgroup_size, [wg, 1, 1], "{}: @workgroup_size", e.name);
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |f: &str| std::fs::read_to_string(root.join(f)).unwrap();
    let mut whole = read(COMMON_FILE);
    for k in &KERNELS {
        assert_eq!(k.source, read(k.file), "{}: embedded text vs file", k.file);
        assert!(
            k.source.contains(&format!("fn {}(", k.entry)),
            "{} is not defined in {}",
            k.entry,
            k.file
        );
        whole = whole + "\n" + &read(k.file);
    }
    assert_eq!(shader_source(), whole);
}

/// Every binding of the WGSL is a row of the table with the same number, name and access,
/// and its element (array stride, or the uniform struct) has the size of the Rust twin
/// (`host_bytes` is a `size_of`). A struct renamed, a field added on one side only, or a
/// binding moved fails here.
#[test]
fn wgsl_bindings_and_struct_sizes_match_the_host() {
    let module = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let bound: Vec<_> = module
        .global_variables
        .iter()
        .filter_map(|(_, g)| g.binding.as_ref().map(|b| (b, g)))
        .collect();
    assert_eq!(
        bound.len(),
        BINDINGS.len(),
        "bindings in the WGSL vs the table"
    );
    for b in &BINDINGS {
        let (rb, g) = bound
            .iter()
            .find(|(rb, _)| rb.group == 0 && rb.binding == b.index)
            .unwrap_or_else(|| panic!("no @group(0) @binding({}) in the WGSL", b.index));
        assert_eq!(rb.binding, b.index);
        assert_eq!(g.name.as_deref(), Some(b.name), "binding {}", b.index);
        let access = match g.space {
            naga::AddressSpace::Uniform => Access::Uniform,
            naga::AddressSpace::Storage { access } if access == naga::StorageAccess::LOAD => {
                Access::Read
            }
            naga::AddressSpace::Storage { .. } => Access::ReadWrite,
            ref s => panic!("{}: address space {s:?}", b.name),
        };
        assert_eq!(access, b.access, "{}", b.name);
        let bytes = match module.types[g.ty].inner {
            naga::TypeInner::Array { stride, .. } => stride as usize,
            _ => layouter[g.ty].size as usize,
        };
        assert_eq!(
            bytes, b.host_bytes,
            "{}: WGSL element bytes vs size_of",
            b.name
        );
    }
}

/// Each kernel's entry point uses exactly the bindings its row lists (so the table says
/// what a kernel reads and writes), and writes its output, whose buffer holds the
/// kernel's floats for every point (the buffer is sized from the binding's row).
#[test]
fn each_kernel_uses_the_bindings_its_row_lists() {
    let module = module();
    let info = validate(&module);
    for k in &KERNELS {
        let (i, _) = module
            .entry_points
            .iter()
            .enumerate()
            .find(|(_, e)| e.name == k.entry)
            .expect("checked above");
        let fi = info.get_entry_point(i);
        let mut used: Vec<u32> = module
            .global_variables
            .iter()
            .filter(|(h, _)| !fi[*h].is_empty())
            .filter_map(|(_, g)| g.binding.as_ref().map(|b| b.binding))
            .collect();
        used.sort();
        let mut want = k.uses.to_vec();
        want.sort();
        assert_eq!(
            used, want,
            "{}: bindings used vs the table's `uses`",
            k.entry
        );
        let out = module
            .global_variables
            .iter()
            .find(|(_, g)| g.binding.as_ref().is_some_and(|b| b.binding == k.output))
            .map(|(h, _)| h)
            .unwrap();
        assert!(
            fi[out].contains(naga::valid::GlobalUse::WRITE),
            "{} does not write its output binding {}",
            k.entry,
            k.output
        );
        let row = &BINDINGS[k.output as usize];
        assert_eq!(
            (row.count, row.host_bytes),
            (Count::PerPoint(k.floats_per_point), size_of::<f32>()),
            "{}: the output buffer's row vs the kernel's floats per point",
            k.entry
        );
    }
}

/// The constants the shaders share with their Rust twins, read from the WGSL source: a change
/// on one side only fails here, not as a silent parity drift.
#[test]
fn wgsl_constants_match_the_rust_twins() {
    use llnf_track::model::llnf::{MAX_RULES, Q_FAR, Q_SKIP};
    let module = module();
    let value = |name: &str| -> f64 {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no constant {name} in the WGSL"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::F32(v)) => v as f64,
            naga::Expression::Literal(naga::Literal::U32(v)) => v as f64,
            ref e => panic!("{name} = {e:?}: not a literal"),
        }
    };
    assert_eq!(value("Q_FAR"), Q_FAR as f64);
    assert_eq!(value("Q_SKIP"), Q_SKIP as f64);
    assert_eq!(value("MAX_RULES"), MAX_RULES as f64);
    assert_eq!(value("HUE"), llnf_track::features::HUE as f64);
    assert_eq!(
        value("WORKGROUP"),
        llnf_track::evaluator::gpu::WORKGROUP as f64
    );
}
