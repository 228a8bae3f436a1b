//! Every shader parses and validates with naga, without a GPU.

use llnf_track::evaluator::gpu::SHADER_SOURCE;

#[test]
fn wgsl_module_parses_and_validates() {
    let module = naga::front::wgsl::parse_str(SHADER_SOURCE)
        .unwrap_or_else(|e| panic!("WGSL parse error:\n{}", e.emit_to_string(SHADER_SOURCE)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("WGSL validation error: {e:?}"));
    let entries: Vec<&str> = module
        .entry_points
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    assert!(
        entries.contains(&"features_main") && entries.contains(&"llnf_main"),
        "{entries:?}"
    );
}

/// The struct layouts the host relies on: Target is 16 u32 (64 bytes), Rule 6 vec4 (96).
#[test]
fn wgsl_struct_sizes_match_the_host() {
    let module = naga::front::wgsl::parse_str(SHADER_SOURCE).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (h, ty) in module.types.iter() {
        let want = match ty.name.as_deref() {
            Some("Target") => 64,
            Some("Rule") => 96,
            Some("Globals") => 16,
            _ => continue,
        };
        assert_eq!(layouter[h].size, want, "{:?}", ty.name);
    }
}

/// The constants the shaders share with their Rust twins, read from the WGSL source: a change
/// on one side only fails here, not as a silent parity drift.
#[test]
fn wgsl_constants_match_the_rust_twins() {
    use llnf_track::model::llnf::{MAX_RULES, Q_FAR, Q_SKIP};
    let module = naga::front::wgsl::parse_str(SHADER_SOURCE).unwrap();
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
    assert_eq!(
        value("WORKGROUP"),
        llnf_track::evaluator::gpu::WORKGROUP as f64
    );
}
