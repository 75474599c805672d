//! Where a figure was made: the CPU model, the SIMD level its float kernels run at, and this
//! build of hiirl, so benches and results say which machine produced them.

use serde::{Deserialize, Serialize};
use std::fmt;

/// This build's version and git commit (`unknown` when built outside a git checkout).
pub fn build_id() -> String {
    format!("{} ({})", env!("CARGO_PKG_VERSION"), env!("HIIRL_COMMIT"))
}

/// Which machine and build made a set of figures (results.json's `made_on`, summary.md's line).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MadeOn {
    /// [`CpuInfo`]'s line, e.g. `AMD EPYC (avx2, fma; no avx512)`.
    pub cpu: String,
    /// [`build_id`]: version and commit.
    pub hiirl: String,
}

impl MadeOn {
    /// This machine and this build.
    pub fn here() -> Self {
        MadeOn {
            cpu: CpuInfo::detect().to_string(),
            hiirl: build_id(),
        }
    }
}

impl fmt::Display for MadeOn {
    /// `AMD EPYC (avx2, fma; no avx512), hiirl 0.1.0 (abc123)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}, hiirl {}", self.cpu, self.hiirl)
    }
}

/// The CPU the process runs on, as the float kernels see it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CpuInfo {
    /// The model name the OS reports (`/proc/cpuinfo`), or the architecture where it has none.
    pub model: String,
    /// The SIMD features that pick kernels at run time, present ones first (e.g. `avx2`, `fma`).
    pub simd: Vec<String>,
    /// Whether AVX-512 (F) is present.
    pub avx512: bool,
}

impl CpuInfo {
    /// Read the CPU of this machine.
    pub fn detect() -> Self {
        CpuInfo {
            model: model_name().unwrap_or_else(|| std::env::consts::ARCH.to_string()),
            simd: simd_features(),
            avx512: has_avx512(),
        }
    }
}

impl fmt::Display for CpuInfo {
    /// `AMD EPYC (avx2, fma; no avx512)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let simd = if self.simd.is_empty() {
            "no simd".to_string()
        } else {
            self.simd.join(", ")
        };
        let wide = if cfg!(target_arch = "x86_64") && !self.avx512 {
            "; no avx512"
        } else {
            ""
        };
        write!(f, "{} ({simd}{wide})", self.model)
    }
}

/// The first `model name` line of `/proc/cpuinfo` (Linux), trimmed.
fn model_name() -> Option<String> {
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    text.lines()
        .find_map(|l| {
            let (key, value) = l.split_once(':')?;
            (key.trim() == "model name").then(|| value.trim().to_string())
        })
        .filter(|m| !m.is_empty())
}

/// The SIMD features that decide which kernels gemm and glibc's libm run.
#[cfg(target_arch = "x86_64")]
fn simd_features() -> Vec<String> {
    let mut found = Vec::new();
    if std::arch::is_x86_feature_detected!("avx512f") {
        found.push("avx512f");
    }
    if std::arch::is_x86_feature_detected!("avx2") {
        found.push("avx2");
    } else if std::arch::is_x86_feature_detected!("avx") {
        found.push("avx");
    } else if std::arch::is_x86_feature_detected!("sse4.1") {
        found.push("sse4.1");
    }
    if std::arch::is_x86_feature_detected!("fma") {
        found.push("fma");
    }
    found.into_iter().map(String::from).collect()
}

#[cfg(target_arch = "aarch64")]
fn simd_features() -> Vec<String> {
    if std::arch::is_aarch64_feature_detected!("neon") {
        vec!["neon".into()]
    } else {
        Vec::new()
    }
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
fn simd_features() -> Vec<String> {
    Vec::new()
}

#[cfg(target_arch = "x86_64")]
fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

#[cfg(not(target_arch = "x86_64"))]
fn has_avx512() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_names_the_model_and_the_simd_level() {
        let cpu = CpuInfo {
            model: "AMD EPYC".into(),
            simd: vec!["avx2".into(), "fma".into()],
            avx512: false,
        };
        let want = if cfg!(target_arch = "x86_64") {
            "AMD EPYC (avx2, fma; no avx512)"
        } else {
            "AMD EPYC (avx2, fma)"
        };
        assert_eq!(cpu.to_string(), want);
        let here = CpuInfo::detect();
        assert!(!here.model.is_empty());
        assert_eq!(here.avx512, here.simd.iter().any(|s| s == "avx512f"));
    }
}
