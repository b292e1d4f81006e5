//! Without an adapter the viewer returns a clear error instead of panicking. Its own test
//! binary: WGPU_BACKEND is process-wide and would hide the adapter from other tests.

use furbake_viewer::{Gpu, ViewerError};

#[test]
fn no_adapter_is_a_clear_error_not_a_panic() {
    // DX12 is not compiled in on Linux (and Metal not off macOS): no adapter can be found.
    let backend = if cfg!(target_os = "windows") {
        "metal"
    } else {
        "dx12"
    };
    std::env::set_var("WGPU_BACKEND", backend);
    let err = match Gpu::headless() {
        Ok(g) => panic!(
            "expected no adapter with WGPU_BACKEND={backend}, got {}",
            g.describe()
        ),
        Err(e) => e,
    };
    assert!(matches!(err, ViewerError::NoAdapter(_)), "{err:?}");
    assert!(err.to_string().contains("no GPU adapter found"), "{err}");

    // The whole `furbake view --screenshot` path reports it the same way.
    let dir = tempfile::tempdir().unwrap();
    let args = furbake_viewer::ViewOptions::screenshot(
        "demo:sphere",
        dir.path().join("out.png"),
        (64, 64),
    );
    let e = furbake_viewer::run(&args).unwrap_err();
    assert!(format!("{e:#}").contains("no GPU adapter found"), "{e:#}");
    assert!(!dir.path().join("out.png").exists());
}
