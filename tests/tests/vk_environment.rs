//! Configuration and driver errors of the Vulkan layer (issue 11 item 9, DESIGN §8): bad
//! `IMSYNTH_TIMEOUT_S` / `IMSYNTH_VALIDATION` values are [`VkError::Config`] naming the variable
//! (the CLI's usage error), and a malformed ICD file, an ICD whose library is missing and an
//! ICD without its hardware are "no usable device" ([`VkError::NoDriver`] or
//! [`VkError::NoDevice`]), never an internal error.
//!
//! The test sets process environment variables, so this file holds one test function and runs
//! its cases in sequence.

use imsynth_vk::{Context, ContextOptions, Validation, VkError};
use std::path::PathBuf;

fn with_env<T>(vars: &[(&str, &str)], f: impl FnOnce() -> T) -> T {
    let saved: Vec<_> = vars
        .iter()
        .map(|(k, _)| (*k, std::env::var_os(k)))
        .collect();
    for (k, v) in vars {
        std::env::set_var(k, v);
    }
    let out = f();
    for (k, v) in saved {
        match v {
            Some(v) => std::env::set_var(k, v),
            None => std::env::remove_var(k),
        }
    }
    out
}

/// A context attempt with only `icd` as the driver manifest.
fn context_with_icd(icd: &std::path::Path) -> Result<Context, VkError> {
    let path = icd.to_str().expect("utf-8 path");
    with_env(
        &[("VK_DRIVER_FILES", path), ("VK_ICD_FILENAMES", path)],
        || {
            Context::new(&ContextOptions {
                validation: Validation::Standard,
                ..ContextOptions::default()
            })
        },
    )
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("vk_environment");
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("scratch file");
    path
}

#[test]
fn configuration_and_driver_errors_have_their_own_variants() {
    for (variable, value) in [
        ("IMSYNTH_TIMEOUT_S", "1e30"),
        ("IMSYNTH_TIMEOUT_S", "-3"),
        ("IMSYNTH_VALIDATION", "bogus"),
    ] {
        match with_env(&[(variable, value)], ContextOptions::from_env) {
            Err(VkError::Config {
                variable: v,
                value: got,
                ..
            }) => assert_eq!((v, got.as_str()), (variable, value)),
            other => panic!("{variable}={value}: expected a configuration error, got {other:?}"),
        }
    }

    let malformed = scratch("malformed_icd.json", "{ \"ICD\": { \"library_path\": ");
    let missing_library = scratch(
        "missing_library_icd.json",
        r#"{ "file_format_version": "1.0.0", "ICD": { "library_path": "/nonexistent/libvulkan_none.so", "api_version": "1.3.0" } }"#,
    );
    for icd in [malformed, missing_library] {
        match context_with_icd(&icd) {
            Err(VkError::NoDriver { call, .. }) => assert!(call.starts_with("vk"), "{call}"),
            Err(e) => panic!("{}: expected no usable driver, got {e:?}", icd.display()),
            Ok(_) => panic!("{}: a context was created", icd.display()),
        }
    }
    // Mesa's RADV manifest on a machine without AMD hardware (the CI machine has none; a
    // machine with an AMD GPU would create a context and is told apart here).
    let radv = PathBuf::from("/usr/share/vulkan/icd.d/radeon_icd.x86_64.json");
    assert!(radv.exists(), "tools/setup.sh installs mesa-vulkan-drivers");
    let amd = imsynth_vk::list_devices()
        .expect("device list")
        .iter()
        .any(|d| d.driver.to_lowercase().contains("radv"));
    match context_with_icd(&radv) {
        Err(VkError::NoDriver { .. } | VkError::NoDevice(_)) => assert!(!amd),
        Err(e) => panic!("RADV without hardware: expected no usable device, got {e:?}"),
        Ok(_) => assert!(amd, "a RADV context without AMD hardware"),
    }
}
