//! The instruction sets the batch kernel runs on, detected at run time.

/// The instruction sets the batch kernel can run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Isa {
    /// x86-64 AVX-512F: one 512-bit register per 16 lanes.
    Avx512,
    /// x86-64 AVX2 with FMA3: two 256-bit registers per 16 lanes.
    Avx2,
    /// x86-64 SSE2 (every x86-64 CPU): four 128-bit registers.
    Sse2,
    /// AArch64 Advanced SIMD (NEON, every AArch64 CPU): four 128-bit
    /// registers.
    Neon,
    /// Plain arrays, whatever the compiler makes of them (every target).
    Portable,
}

impl Isa {
    /// The fastest instruction set available on this CPU: on x86-64
    /// AVX-512, then AVX2, then SSE2 (`cargo run --release --example
    /// eval_speed` measures each); on AArch64 NEON; elsewhere the portable
    /// lanes.
    #[must_use]
    pub fn best() -> Isa {
        [Isa::Neon, Isa::Avx512, Isa::Avx2, Isa::Sse2].into_iter().find(|i| i.is_available()).unwrap_or(Isa::Portable)
    }

    /// Whether this CPU can run the instruction set.
    #[must_use]
    pub fn is_available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "aarch64")]
            Isa::Neon => true,
            _ => false,
        }
    }

    /// All instruction sets this CPU can run, fastest first.
    #[must_use]
    pub fn available() -> Vec<Isa> {
        [Isa::Neon, Isa::Avx512, Isa::Avx2, Isa::Sse2, Isa::Portable].into_iter().filter(|i| i.is_available()).collect()
    }
}
