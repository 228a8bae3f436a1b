//! Run-time CPU feature checks for the hot loops that are compiled twice (baseline and
//! AVX2). Both builds run the same IEEE operations in the same order — no fused
//! multiply-add — so they return the same bits; AVX2 only does more of them per
//! instruction.

/// Whether this CPU has AVX2 (the check is cached by the standard library). Setting
/// `LLNF_NO_AVX2` in the environment forces the baseline build (for comparisons).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn avx2() -> bool {
    use std::sync::OnceLock;
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        std::is_x86_feature_detected!("avx2") && std::env::var_os("LLNF_NO_AVX2").is_none()
    })
}

/// The body of a hot function, compiled for AVX2 where the CPU has it ([`avx2`]) and as the
/// crate is built elsewhere: the one run-time dispatch of the hot loops. Written as a
/// signature and an expression (a call of the `#[inline(always)]` function holding the
/// loop): `dispatch!(fn(a: A, b: B) -> R { body(a, b) })`, the last statement of the
/// function whose arguments `a`, `b` are. The expression is compiled twice, once in a
/// `#[target_feature(enable = "avx2")]` function (the `inline(always)` body is inlined
/// into it, so its loops use AVX2) and once as it stands.
///
/// (Passing a closure to one function that calls it on both paths does not do this: the
/// closure has two call sites and, when large, LLVM inlines it into neither, so the AVX2
/// copy was a jump to the baseline code. Objdump showed it; the signature here avoids it.)
macro_rules! dispatch {
    (fn($($a:ident: $t:ty),* $(,)?) -> $r:ty { $body:expr }) => {{
        #[cfg(target_arch = "x86_64")]
        if $crate::simd::avx2() {
            #[target_feature(enable = "avx2")]
            fn with_avx2($($a: $t),*) -> $r {
                $body
            }
            // SAFETY: the CPU has AVX2 (checked at run time)
            return unsafe { with_avx2($($a),*) };
        }
        $body
    }};
}
pub(crate) use dispatch;
