//! Which instruction set the hand-written kernels run on: the best this CPU has, or the one
//! `GRASPNET_KERNELS` names, so that a bench can measure the AVX2 path on an AVX-512 machine
//! and a test can run every path the CPU has against the plain one.
//!
//! Every kernel module (conv_kernels, bilinear, the pool, the host's views) asks [`Isa::chosen`]
//! for its path, and hands out a path's unsafe code only where [`Isa::runs_here`] says the CPU
//! has it: that check is what makes their safe wrappers sound.

use std::fmt;

/// The environment variable that forces a path: `plain`, `avx2`, `avx512` or `neon`.
pub const VAR: &str = "GRASPNET_KERNELS";

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// Loops the compiler vectorises for the target's baseline (SSE2 on x86-64, NEON on
    /// aarch64).
    Plain,
    /// AVX2 with FMA: eight lanes, and gathers (AMD since Zen, Intel since Haswell).
    Avx2,
    /// AVX-512 F and BW with FMA: sixteen lanes and mask registers (Intel Xeon since Skylake,
    /// AMD since Zen 4).
    Avx512,
    /// aarch64's NEON, four lanes a register: every 64-bit ARM CPU has it, so it is chosen at
    /// compile time. Where a kernel has no NEON code of its own, the plain loops run (which
    /// the compiler vectorises for NEON).
    Neon,
}

impl Isa {
    pub const ALL: [Isa; 4] = [Isa::Plain, Isa::Avx2, Isa::Avx512, Isa::Neon];

    pub fn name(self) -> &'static str {
        match self {
            Isa::Plain => "plain",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
            Isa::Neon => "neon",
        }
    }

    /// Whether this CPU can run the path.
    pub fn runs_here(self) -> bool {
        match self {
            Isa::Plain => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512bw")
                    && std::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Isa::Avx2 | Isa::Avx512 => false,
            Isa::Neon => cfg!(target_arch = "aarch64"),
        }
    }

    /// The best path this CPU has.
    pub fn best() -> Isa {
        *Isa::ALL
            .iter()
            .rev()
            .find(|i| i.runs_here())
            .expect("plain runs everywhere")
    }

    /// Every path this CPU has, the plain one first: what the tests compare.
    pub fn runnable() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.runs_here()).collect()
    }

    /// The paths compiled in that this CPU cannot run: what the tests say they skipped.
    pub fn not_here() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| !i.runs_here()).collect()
    }

    /// The path the kernels run on: `GRASPNET_KERNELS` where it is set, else the best.
    ///
    /// Panics, once, where the variable names a path this CPU cannot run or no path at all:
    /// running a path the CPU lacks would be undefined behaviour, and quietly running another
    /// would make a bench's figure lie about its path.
    pub fn chosen() -> Isa {
        static CHOSEN: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *CHOSEN.get_or_init(|| Isa::from_env().unwrap_or_else(|e| panic!("{e}")))
    }

    /// What `GRASPNET_KERNELS` asks for, or why this CPU cannot give it: for a program to
    /// refuse at its start, before any motion, rather than panic at its first inference.
    pub fn from_env() -> Result<Isa, String> {
        match std::env::var(VAR) {
            Err(_) => Ok(Isa::best()),
            Ok(name) => Isa::parse(&name),
        }
    }

    /// A path by name, for this CPU: `best` or one of [`Isa::ALL`]'s names.
    pub fn parse(name: &str) -> Result<Isa, String> {
        let name = name.trim();
        if name.eq_ignore_ascii_case("best") || name.is_empty() {
            return Ok(Isa::best());
        }
        let Some(isa) = Isa::ALL.into_iter().find(|i| i.name().eq_ignore_ascii_case(name)) else {
            let names: Vec<_> = Isa::ALL.iter().map(|i| i.name()).collect();
            return Err(format!(
                "{VAR}={name}: not a kernel path; one of best, {}",
                names.join(", ")
            ));
        };
        if !isa.runs_here() {
            return Err(format!(
                "{VAR}={name}: this CPU ({}) cannot run the {name} path; it runs {}",
                cpu_model(),
                Isa::runnable()
                    .iter()
                    .map(|i| i.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        Ok(isa)
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The CPU's model name as the OS reports it (Linux's /proc/cpuinfo), else the architecture.
pub fn cpu_model() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    info.lines()
        .find_map(|l| {
            let (key, value) = l.split_once(':')?;
            matches!(key.trim(), "model name" | "Model" | "CPU part").then(|| value.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// One line for a bench or a test log: the CPU, the paths it has, and the one chosen.
pub fn summary() -> String {
    let names = |v: Vec<Isa>| v.iter().map(|i| i.name()).collect::<Vec<_>>().join(", ");
    let missing = Isa::not_here();
    format!(
        "CPU {}; kernel paths it runs: {}{}; chosen: {}",
        cpu_model(),
        names(Isa::runnable()),
        if missing.is_empty() {
            String::new()
        } else {
            format!(" (not on this CPU: {})", names(missing))
        },
        Isa::chosen()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_is_named_and_refused_where_the_cpu_lacks_it() {
        assert_eq!(Isa::parse("plain"), Ok(Isa::Plain));
        assert_eq!(Isa::parse(" BEST "), Ok(Isa::best()));
        assert!(Isa::parse("sse9").unwrap_err().contains("not a kernel path"));
        for isa in Isa::not_here() {
            let e = Isa::parse(isa.name()).unwrap_err();
            assert!(e.contains("cannot run"), "{e}");
        }
        for isa in Isa::runnable() {
            assert_eq!(Isa::parse(isa.name()), Ok(isa));
        }
        assert_eq!(Isa::runnable()[0], Isa::Plain);
        assert!(Isa::runnable().contains(&Isa::chosen()));
    }
}
