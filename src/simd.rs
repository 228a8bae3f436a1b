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

/// Run `body` compiled for AVX2 where the CPU has it ([`avx2`]), else as the crate is
/// built: the one run-time dispatch of the hot loops. `body` is a closure that calls an
/// `#[inline(always)]` function holding the loop, so that the loop is compiled into both
/// copies (the AVX2 one is a `#[target_feature]` function the closure is inlined into).
#[inline(always)]
pub fn dispatch<R>(body: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        #[target_feature(enable = "avx2")]
        fn with_avx2<R>(body: impl FnOnce() -> R) -> R {
            body()
        }
        // SAFETY: the CPU has AVX2 (checked at run time)
        return unsafe { with_avx2(body) };
    }
    body()
}
