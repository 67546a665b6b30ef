//! The environment the CLI reads (issue 11 item 9, DESIGN §8): a bad `IMSYNTH_TIMEOUT_S` or
//! `IMSYNTH_VALIDATION` is a usage error (2) naming the variable and what is accepted; a
//! malformed driver manifest or a driver without its hardware is "no usable device" (69).

mod common;
use common::{assert_fails, imsynth, scratch, write, TINY};

fn render_args(dir: &std::path::Path) -> (String, String) {
    (
        write(dir, "tiny.toml", TINY),
        dir.join("o.exr").to_string_lossy().into_owned(),
    )
}

#[test]
fn bad_environment_values_exit_2_naming_the_variable() {
    let dir = scratch("cli-environment", "values");
    let (scene, out) = render_args(&dir);
    for (variable, value, accepted) in [
        ("IMSYNTH_TIMEOUT_S", "1e30", "(0, 86400]"),
        ("IMSYNTH_TIMEOUT_S", "0", "(0, 86400]"),
        ("IMSYNTH_TIMEOUT_S", "ten", "(0, 86400]"),
        ("IMSYNTH_VALIDATION", "bogus", "gpu"),
    ] {
        let run = imsynth(
            &["render", &scene, "--backend", "gpu", "--out", &out],
            &[(variable, value)],
        );
        assert_fails(&run, 2, &[variable, value, accepted]);
        assert!(!std::path::Path::new(&out).exists());
    }
}

#[test]
fn broken_driver_manifests_exit_69() {
    let dir = scratch("cli-environment", "drivers");
    let (scene, out) = render_args(&dir);
    let malformed = write(
        &dir,
        "malformed_icd.json",
        "{ \"ICD\": { \"library_path\": ",
    );
    let no_library = write(
        &dir,
        "no_library_icd.json",
        r#"{ "file_format_version": "1.0.0", "ICD": { "library_path": "/nonexistent/libvulkan_none.so", "api_version": "1.3.0" } }"#,
    );
    for icd in [malformed.as_str(), no_library.as_str()] {
        let env = [("VK_DRIVER_FILES", icd), ("VK_ICD_FILENAMES", icd)];
        assert_fails(&imsynth(&["devices"], &env), 69, &[]);
        let run = imsynth(&["render", &scene, "--backend", "gpu", "--out", &out], &env);
        assert_fails(&run, 69, &[]);
        assert!(!std::path::Path::new(&out).exists());
    }
}
