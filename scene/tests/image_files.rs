//! EXR and PNG files: bit-exact round trip with header attributes, atomic writes that leave
//! nothing behind on failure, corrupt or truncated input rejected without panicking.

use std::path::{Path, PathBuf};

use exr::prelude::WritableImage;
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_scene::io::exr::{
    decode_exr, read_exr, write_exr, ExrMetadata, ATTR_DEVICE, ATTR_DRIVER, ATTR_SCENE_HASH,
    ATTR_VERSION,
};
use imsynth_scene::io::png::write_png;
use imsynth_scene::ImageIoError;
use proptest::prelude::*;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("image_files")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect();
    v.sort();
    v
}

fn meta() -> ExrMetadata {
    ExrMetadata {
        device: "llvmpipe (LLVM 15.0.6, 256 bits)".into(),
        driver: "Mesa 22.3.6".into(),
        scene_hash: 0x0123_4567_89ab_cdef,
        version: "0.1.0".into(),
    }
}

/// A framebuffer whose every sample comes from `seed` (any f32 bit pattern: NaNs with
/// payloads, infinities, subnormals, -0).
fn framebuffer(width: u32, height: u32, seed: &[u32]) -> Framebuffer {
    let word = |k: usize| {
        seed[k % seed.len()].rotate_left((k % 32) as u32) ^ (k as u32).wrapping_mul(0x9e37_79b9)
    };
    let f = |k: usize| f32::from_bits(word(k));
    let mut fb = Framebuffer::new(width, height, [0.0; 4]);
    for i in 0..fb.len() {
        let k = 10 * i;
        fb.color[i] = [f(k), f(k + 1), f(k + 2), f(k + 3)];
        fb.depth[i] = f(k + 4);
        fb.normal[i] = [f(k + 5), f(k + 6), f(k + 7)];
        fb.id[i] = word(k + 8);
        fb.prim[i] = word(k + 9);
    }
    fb
}

/// Bit patterns of every channel, so NaNs compare equal.
fn bits(fb: &Framebuffer) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let floats = fb
        .color
        .iter()
        .flat_map(|c| c.map(f32::to_bits))
        .chain(fb.depth.iter().map(|d| d.to_bits()))
        .chain(fb.normal.iter().flat_map(|n| n.map(f32::to_bits)))
        .collect();
    (floats, fb.id.clone(), fb.prim.clone())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn exr_round_trip_is_bit_exact_with_header_attributes(
        width in 1u32..40, height in 1u32..40, seed in proptest::collection::vec(any::<u32>(), 1..64)
    ) {
        let dir = scratch(&format!("round-trip-{width}-{height}-{}", seed[0]));
        let path = dir.join("a.exr");
        let fb = framebuffer(width, height, &seed);
        write_exr(&path, &fb, &meta()).unwrap();
        let back = read_exr(&path).unwrap();
        prop_assert_eq!((back.framebuffer.width, back.framebuffer.height), (width, height));
        prop_assert!(bits(&back.framebuffer) == bits(&fb), "channel data differ");
        let a = &back.attributes;
        prop_assert_eq!(a.get(ATTR_DEVICE).map(String::as_str), Some("llvmpipe (LLVM 15.0.6, 256 bits)"));
        prop_assert_eq!(a.get(ATTR_DRIVER).map(String::as_str), Some("Mesa 22.3.6"));
        prop_assert_eq!(a.get(ATTR_SCENE_HASH).map(String::as_str), Some("fnv1a64:0123456789abcdef"));
        prop_assert_eq!(a.get(ATTR_VERSION).map(String::as_str), Some("0.1.0"));
        prop_assert_eq!(entries(&dir), vec!["a.exr".to_string()]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn exr_round_trip_keeps_special_values() {
    let dir = scratch("special");
    let path = dir.join("s.exr");
    let mut fb = Framebuffer::new(3, 2, [0.1, 0.2, 0.3, 1.0]);
    fb.depth[1] = 2.5;
    fb.depth[2] = f32::from_bits(0x7fc0_1234); // NaN with a payload
    fb.color[3] = [-0.0, f32::MIN_POSITIVE / 8.0, f32::MAX, f32::NEG_INFINITY];
    fb.id[4] = u32::MAX;
    fb.prim[5] = 7;
    write_exr(&path, &fb, &meta()).unwrap();
    let back = read_exr(&path).unwrap().framebuffer;
    assert_eq!(bits(&back), bits(&fb));
    assert_eq!(back.depth[0], f32::INFINITY);
}

/// A valid imsynth EXR as bytes (written once; tests run in parallel).
fn valid_exr_bytes() -> Vec<u8> {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| {
            let path = scratch("valid-bytes").join("v.exr");
            write_exr(
                &path,
                &framebuffer(17, 9, &[1, 2, 3, 0x3f80_0000, 0x7f80_0000]),
                &meta(),
            )
            .unwrap();
            std::fs::read(path).unwrap()
        })
        .clone()
}

#[test]
fn truncated_exr_is_an_error_not_a_panic() {
    let bytes = valid_exr_bytes();
    assert!(decode_exr(&bytes, Path::new("v.exr")).is_ok());
    for len in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
        match decode_exr(&bytes[..len], Path::new("v.exr")) {
            Err(ImageIoError::Invalid { reason, .. }) => {
                assert!(reason.starts_with("not a readable imsynth EXR"), "{reason}")
            }
            other => panic!("truncated to {len} of {} bytes: {other:?}", bytes.len()),
        }
    }
}

#[test]
fn exr_from_missing_file_is_an_io_error() {
    let dir = scratch("missing");
    let e = read_exr(&dir.join("none.exr")).unwrap_err();
    assert!(matches!(e, ImageIoError::File(_)), "{e:?}");
    assert!(e.to_string().contains("none.exr"));
}

#[test]
fn exr_without_imsynth_channels_is_rejected() {
    let dir = scratch("foreign");
    let path = dir.join("rgba.exr");
    exr::prelude::write_rgba_file(&path, 4, 4, |_, _| (0.5f32, 0.5f32, 0.5f32, 1.0f32)).unwrap();
    let e = read_exr(&path).unwrap_err().to_string();
    assert!(e.contains("channels are [A:F32 B:F32 G:F32 R:F32]"), "{e}");
    // Two parts are refused too.
    let layer = |name: &str| {
        exr::prelude::Layer::new(
            (2, 2),
            exr::prelude::LayerAttributes::named(name),
            exr::prelude::Encoding::UNCOMPRESSED,
            exr::prelude::SpecificChannels::rgba(|_| (0.0f32, 0.0f32, 0.0f32, 0.0f32)),
        )
    };
    let two = exr::prelude::Image::empty(exr::prelude::ImageAttributes::new(
        exr::prelude::IntegerBounds::from_dimensions((2, 2)),
    ))
    .with_layer(layer("a"))
    .with_layer(layer("b"));
    two.write().to_file(dir.join("two.exr")).unwrap();
    let e = read_exr(&dir.join("two.exr")).unwrap_err().to_string();
    assert!(e.contains("2 parts, expected 1"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn corrupt_exr_is_an_error_or_a_valid_image_never_a_panic(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)
    ) {
        let mut bytes = valid_exr_bytes();
        for (at, value) in flips {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if let Ok(image) = decode_exr(&bytes, Path::new("c.exr")) {
            let fb = image.framebuffer;
            prop_assert_eq!(fb.depth.len(), fb.width as usize * fb.height as usize);
        }
    }
}

#[test]
fn exr_write_into_missing_folder_fails_and_leaves_nothing() {
    let dir = scratch("no-folder");
    let path = dir.join("absent").join("a.exr");
    let e = write_exr(&path, &framebuffer(2, 2, &[1]), &meta()).unwrap_err();
    assert!(matches!(e, ImageIoError::File(_)), "{e:?}");
    assert!(entries(&dir).is_empty());
    let e = write_png(&dir.join("absent").join("a.png"), &framebuffer(2, 2, &[1])).unwrap_err();
    assert!(matches!(e, ImageIoError::File(_)), "{e:?}");
    assert!(entries(&dir).is_empty());
}

#[test]
fn exr_write_onto_a_folder_is_refused_and_leaves_nothing() {
    // The target is a folder: refused before anything is written (a folder, device or FIFO is
    // never replaced; the rename-failure path is tested in `imsynth_scene::io::atomic_write`).
    let dir = scratch("onto-folder");
    std::fs::create_dir(dir.join("a.exr")).unwrap();
    let e = write_exr(&dir.join("a.exr"), &framebuffer(8, 8, &[5, 6]), &meta()).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    assert_eq!(entries(&dir), ["a.exr"]);
    assert!(entries(&dir.join("a.exr")).is_empty());
}

#[test]
fn exr_write_into_unwritable_location_fails_and_leaves_nothing() {
    // procfs refuses new files even to root (a chmod'ed folder would not stop root).
    let path = Path::new("/proc/imsynth-test-output.exr");
    assert!(write_exr(path, &framebuffer(2, 2, &[1]), &meta()).is_err());
    assert!(!path.exists());
}

#[test]
fn exr_write_keeps_previous_file_when_framebuffer_is_inconsistent() {
    let dir = scratch("inconsistent");
    let path = dir.join("a.exr");
    write_exr(&path, &framebuffer(4, 4, &[9]), &meta()).unwrap();
    let before = std::fs::read(&path).unwrap();
    let mut bad = framebuffer(4, 4, &[9]);
    bad.id.pop();
    let e = write_exr(&path, &bad, &meta()).unwrap_err();
    assert!(matches!(e, ImageIoError::Encode { .. }), "{e:?}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(entries(&dir), ["a.exr"]);
}

#[test]
fn png_preview_is_srgb_encoded_and_clamped() {
    let dir = scratch("png");
    let path = dir.join("p.png");
    let mut fb = Framebuffer::new(2, 2, [0.0, 0.0, 0.0, 1.0]);
    fb.color = vec![
        [0.5, 1.0, 0.0, 1.0],
        [2.0, -1.0, f32::NAN, 0.5],
        [0.002, 0.2, 0.8, 0.0],
        [1.0; 4],
    ];
    write_png(&path, &fb).unwrap();
    let img = image::open(&path).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (2, 2));
    assert_eq!(img.get_pixel(0, 0).0, [188, 255, 0, 255]);
    assert_eq!(img.get_pixel(1, 0).0, [255, 0, 0, 128]);
    // 0.002 -> 12.92 * 0.002 * 255 = 6.6; 0.2 -> 124; 0.8 -> 231.
    assert_eq!(img.get_pixel(0, 1).0, [7, 124, 231, 0]);
    assert_eq!(entries(&dir), ["p.png"]);
}
