//! SIMD register hygiene around dense linear algebra.
//!
//! faer's matrix kernels (the `gemm` crate, dispatched at run time to AVX2/AVX-512) can return
//! with the upper halves of the vector registers still in use. Code compiled for the x86-64
//! baseline (SSE2 encodings, as this workspace and the standard library are) then runs into
//! the AVX-SSE transition penalty on Intel cores: every legacy-SSE instruction waits on the
//! dirty upper state. Measured in fwt-bvp2d: the BEM influence-matrix set-up (scalar `ln` and
//! `atan` loops) took 1.6-1.8 s instead of 0.08-0.11 s when it ran after one solve of a
//! 736-element system. `vzeroupper` ends that state; it costs a few cycles.

/// Clears the upper halves of the vector registers (`vzeroupper`) when the CPU has AVX; a
/// no-op elsewhere. Call it after a dense kernel and before long scalar loops.
#[inline]
pub fn clear_upper_simd_state() {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked above), which is all `vzeroupper` needs.
            unsafe { zero_upper() }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

#[cfg(test)]
mod tests {
    #[test]
    fn clearing_keeps_live_floating_point_values() {
        let values: Vec<f64> = (0..64).map(|i| (i as f64).sqrt()).collect();
        let before: f64 = values.iter().sum();
        super::clear_upper_simd_state();
        let after: f64 = values.iter().sum();
        assert_eq!(before.to_bits(), after.to_bits());
    }
}
