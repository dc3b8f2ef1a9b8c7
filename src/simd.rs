//! The instruction sets the hand-vectorised kernels are compiled for (the rod's step in
//! [`crate::rod`], the network's training in [`crate::model`]), and which of them this CPU
//! runs. Each kernel computes the same bits on every instruction set it has; the widest is
//! only the fastest.

/// An instruction set a kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512F (with its fused multiply-add).
    Avx512,
    /// AVX2 with FMA.
    Avx2Fma,
    /// The target's default (SSE2 on x86_64): no target features.
    Portable,
}

impl Isa {
    /// Every instruction set, widest first.
    pub const ALL: [Isa; 3] = [Isa::Avx512, Isa::Avx2Fma, Isa::Portable];

    /// The widest instruction set this CPU runs (the CPU's features are read once by std).
    pub fn widest() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx2Fma;
            }
        }
        Isa::Portable
    }

    /// The instruction sets this CPU runs, widest first: what a test of "every build computes
    /// the same bits" goes through.
    pub fn available() -> Vec<Isa> {
        Isa::ALL
            .into_iter()
            .filter(|isa| isa.rank() >= Isa::widest().rank())
            .collect()
    }

    /// The narrower of `self` and `other`.
    pub fn narrower(self, other: Isa) -> Isa {
        if other.rank() > self.rank() {
            other
        } else {
            self
        }
    }

    /// The name used in logs and in `ELASTOSS_STEP_KERNEL`: "avx512", "avx2" or "portable".
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2Fma => "avx2",
            Isa::Portable => "portable",
        }
    }

    /// The instruction set of `name` ([`Isa::name`]).
    pub fn from_name(name: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|isa| isa.name() == name)
    }

    /// The position in [`Isa::ALL`]: higher is narrower.
    fn rank(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_widest_is_available_and_portable_always_is() {
        let available = Isa::available();
        assert_eq!(available[0], Isa::widest());
        assert_eq!(available.last(), Some(&Isa::Portable));
        assert_eq!(Isa::Avx512.narrower(Isa::Avx2Fma), Isa::Avx2Fma);
        assert_eq!(Isa::Portable.narrower(Isa::Avx512), Isa::Portable);
        for isa in Isa::ALL {
            assert_eq!(Isa::from_name(isa.name()), Some(isa));
        }
        assert_eq!(Isa::from_name("sse9"), None);
    }
}
