// The LLNF model, paper eq. 7–9 — the GPU twin of src/model/llnf/mod.rs.
//   A_r = a_r · x + a0_r                      (eq. 7)
//   w_r = exp(−(x − c_r)ᵀ Σ_r⁻¹ (x − c_r))     (eq. 8, Σ diagonal)
//   y   = Σ w_r A_r / Σ w_r                   (eq. 9)
// evaluated as exp(−(q_r − q_min)) so it never underflows; y = 0 when q_min > Q_FAR.
// The sums here run rule by rule with WGSL's exp; the CPU twin sums in 8 interleaved lanes
// with its own exp (within 2 ulp): the two agree within the parity tests' 1e-4.

const Q_FAR: f32 = 60.0; // = llnf::Q_FAR (tests/shaders.rs compares)
const Q_SKIP: f32 = 17.0; // = llnf::Q_SKIP (tests/shaders.rs compares)
const MAX_RULES: u32 = 64u; // = llnf::MAX_RULES (tests/shaders.rs compares)

// The hue difference on the circle, folded to [−½, ½] (round: half to even, as the CPU's).
const HUE: u32 = 3u; // = features::HUE (tests/shaders.rs compares)

fn mahalanobis(x: array<f32, 6>, r: Rule, circular_hue: bool) -> f32 {
    let c = array<f32, 6>(r.c_lo.x, r.c_lo.y, r.c_lo.z, r.c_lo.w, r.c_hi.x, r.c_hi.y);
    let iv = array<f32, 6>(r.iv_lo.x, r.iv_lo.y, r.iv_lo.z, r.iv_lo.w, r.iv_hi.x, r.iv_hi.y);
    var q = 0.0;
    for (var i = 0u; i < 6u; i = i + 1u) {
        var t = x[i] - c[i];
        if (circular_hue && i == HUE) {
            t = t - round(t);
        }
        q = q + t * t * iv[i];
    }
    return q;
}

fn llnf_eval(x: array<f32, 6>, t: Target) -> f32 {
    if (t.n_rules == 0u) {
        return 0.0;
    }
    let n = min(t.n_rules, MAX_RULES);
    var q: array<f32, 64>;
    var q_min = 3.4e38;
    for (var k = 0u; k < n; k = k + 1u) {
        q[k] = mahalanobis(x, rules[t.rule_base + k], t.circular_hue != 0u);
        q_min = min(q_min, q[k]);
    }
    if (q_min > Q_FAR) {
        return 0.0;
    }
    var num = 0.0;
    var den = 0.0;
    for (var k = 0u; k < n; k = k + 1u) {
        if (q[k] - q_min > Q_SKIP) {
            continue;
        }
        let r = rules[t.rule_base + k];
        let w = exp(-(q[k] - q_min));
        let a = array<f32, 6>(r.a_lo.x, r.a_lo.y, r.a_lo.z, r.a_lo.w, r.a_hi.x, r.a_hi.y);
        var av = r.a_hi.z;
        for (var i = 0u; i < 6u; i = i + 1u) {
            av = av + a[i] * x[i];
        }
        num = num + w * av;
        den = den + w;
    }
    return num / den;
}

@compute @workgroup_size(64)
fn llnf_main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = point_index(gid, nwg);
    if (i >= globals.n_points) {
        return;
    }
    let p = points[i];
    let t = targets[p.z];
    y_out[i] = llnf_eval(features_at(p.x, p.y, t), t);
}
