//! What this build is and what the CPU it runs on has: for `ps.show_config()` and bug
//! reports.

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The x86-64 features the lanes' code paths depend on, in order.
const FEATURES: [&str; 5] = ["sse2", "avx", "avx2", "fma", "avx512f"];

/// Whether the running CPU has `feature` (always false off x86-64).
fn detected(feature: &str) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        match feature {
            "sse2" => std::arch::is_x86_feature_detected!("sse2"),
            "avx" => std::arch::is_x86_feature_detected!("avx"),
            "avx2" => std::arch::is_x86_feature_detected!("avx2"),
            "fma" => std::arch::is_x86_feature_detected!("fma"),
            "avx512f" => std::arch::is_x86_feature_detected!("avx512f"),
            _ => false,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = feature;
        false
    }
}

/// Whether this build was compiled to use `feature` everywhere (`-C target-cpu` or
/// `target-feature`).
fn compiled(feature: &str) -> bool {
    match feature {
        "sse2" => cfg!(target_feature = "sse2"),
        "avx" => cfg!(target_feature = "avx"),
        "avx2" => cfg!(target_feature = "avx2"),
        "fma" => cfg!(target_feature = "fma"),
        "avx512f" => cfg!(target_feature = "avx512f"),
        _ => false,
    }
}

/// The build and the CPU: the SIMD lanes and register width the ensembles use, the
/// instruction-set features compiled in, those the CPU reports, and the compiled ones it
/// lacks (non-empty: the build cannot run correctly here).
#[pyfunction]
pub fn build_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("lanes", parastab_core::ensemble::LANES)?;
    out.set_item("register_bits", parastab_core::ensemble::REGISTER_BITS)?;
    let compiled_in: Vec<&str> = FEATURES.into_iter().filter(|f| compiled(f)).collect();
    let seen: Vec<&str> = FEATURES.into_iter().filter(|f| detected(f)).collect();
    let missing: Vec<&str> = compiled_in
        .iter()
        .copied()
        .filter(|f| !detected(f))
        .collect();
    out.set_item("compiled_features", compiled_in)?;
    out.set_item("cpu_features", seen)?;
    out.set_item("missing_features", missing)?;
    out.set_item("target_arch", std::env::consts::ARCH)?;
    Ok(out)
}
