// Local colour features, paper eq. 3 — the GPU twin of src/features/mod.rs.
// Mean of r, g, b, h, s, v over the (2d+1)² window, clamped at the frame border
// (pixels outside the frame are left out). Hue: plain mean, or circular mean of
// (cos 2πh, sin 2πh) folded back to [0, 1).

const TAU: f32 = 6.283185307179586;

// HSV of one pixel; the branch is chosen on the integer channels, as on the CPU.
fn rgb_to_hsv(r: i32, g: i32, b: i32) -> vec3<f32> {
    let mx = max(max(r, g), b);
    let mn = min(min(r, g), b);
    let delta = mx - mn;
    let v = f32(mx) / 255.0;
    var s = 0.0;
    if (mx > 0) {
        s = f32(delta) / f32(mx);
    }
    var h = 0.0;
    if (delta > 0) {
        let dl = 6.0 * f32(delta);
        if (mx == r) {
            h = f32(g - b) / dl;
            if (h < 0.0) {
                h = h + 1.0;
            }
        } else if (mx == g) {
            h = f32(b - r) / dl + 1.0 / 3.0;
        } else {
            h = f32(r - g) / dl + 2.0 / 3.0;
        }
    }
    return vec3<f32>(h, s, v);
}

fn circular_hue(c: f32, s: f32) -> f32 {
    if (c * c + s * s < 1e-12) {
        return 0.0;
    }
    var h = atan2(s, c) / TAU;
    if (h < 0.0) {
        h = h + 1.0;
    }
    if (h >= 1.0) {
        return 0.0;
    }
    return h;
}

fn features_at(px: u32, py: u32, t: Target) -> array<f32, 6> {
    let d = i32(t.radius);
    let x0 = max(i32(px) - d, 0);
    let x1 = min(i32(px) + d, i32(t.frame_w) - 1);
    let y0 = max(i32(py) - d, 0);
    let y1 = min(i32(py) + d, i32(t.frame_h) - 1);
    var acc_r = 0.0;
    var acc_g = 0.0;
    var acc_b = 0.0;
    var acc_h = 0.0;  // plain hue, or cos
    var acc_hs = 0.0; // sin
    var acc_s = 0.0;
    var acc_v = 0.0;
    for (var y = y0; y <= y1; y = y + 1) {
        let row = t.pixel_base + u32(y - i32(t.crop_y0)) * t.crop_w;
        for (var x = x0; x <= x1; x = x + 1) {
            let p = pixels[row + u32(x - i32(t.crop_x0))];
            let r = i32(p & 0xffu);
            let g = i32((p >> 8u) & 0xffu);
            let b = i32((p >> 16u) & 0xffu);
            let hsv = rgb_to_hsv(r, g, b);
            acc_r = acc_r + f32(r);
            acc_g = acc_g + f32(g);
            acc_b = acc_b + f32(b);
            if (t.hue_mode == 0u) {
                acc_h = acc_h + hsv.x;
            } else {
                let a = hsv.x * TAU;
                acc_h = acc_h + cos(a);
                acc_hs = acc_hs + sin(a);
            }
            acc_s = acc_s + hsv.y;
            acc_v = acc_v + hsv.z;
        }
    }
    let n = f32((x1 - x0 + 1) * (y1 - y0 + 1));
    var hue = acc_h / n;
    if (t.hue_mode != 0u) {
        hue = circular_hue(acc_h / n, acc_hs / n);
    }
    return array<f32, 6>(acc_r / (255.0 * n), acc_g / (255.0 * n), acc_b / (255.0 * n), hue, acc_s / n, acc_v / n);
}

@compute @workgroup_size(64)
fn features_main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = point_index(gid, nwg);
    if (i >= globals.n_points) {
        return;
    }
    let p = points[i];
    let f = features_at(p.x, p.y, targets[p.z]);
    for (var k = 0u; k < 6u; k = k + 1u) {
        feats_out[i * 6u + k] = f[k];
    }
}
