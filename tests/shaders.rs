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

/// The struct layouts the host relies on: Target is 12 u32 (48 bytes), Rule 6 vec4 (96).
#[test]
fn wgsl_struct_sizes_match_the_host() {
    let module = naga::front::wgsl::parse_str(SHADER_SOURCE).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (h, ty) in module.types.iter() {
        let want = match ty.name.as_deref() {
            Some("Target") => 48,
            Some("Rule") => 96,
            Some("Globals") => 16,
            _ => continue,
        };
        assert_eq!(layouter[h].size, want, "{:?}", ty.name);
    }
}
