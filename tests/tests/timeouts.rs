//! `IMSYNTH_TIMEOUT_S` bounds wall time (issue 11 item 7, DESIGN §6): a fence wait that runs
//! past the limit returns [`VkError::Timeout`], and dropping what the GPU may still use (the
//! batch, buffers, pipeline, context) never waits for the device: the caller is back within the
//! timeout plus [`ABANDON_GRACE`] even while the device keeps running the work.
//!
//! The work is `shaders/test/spin.comp`: 65535 x 16 workgroups of 64 invocations, each running
//! 10^12 rounds of a chain of dependent loads (llvmpipe stops each loop nest after 65535
//! rounds): far longer than the timeout on any device, so it still runs when the timeout fires.
//! The bound checked is generous (timeout + grace + 4 s): it is a bound on waiting, not a speed
//! assertion. Before the fix `Batch::drop` waited for the device to go idle, and this test
//! failed at its channel timeout.

use imsynth_vk::context::ABANDON_GRACE;
use imsynth_vk::{
    shaders, Batch, Buffer, ComputePipeline, Context, ContextOptions, Validation, VkError,
};
use std::time::{Duration, Instant};

/// The spin kernel's table (256 pseudo-random words) and its result slot.
fn table() -> Vec<u32> {
    let mut v: Vec<u32> = (0..256_u32)
        .map(|i| i.wrapping_mul(0x9e37_79b9).rotate_left(7) ^ 0x5bd1_e995)
        .collect();
    v.push(0);
    v
}

/// What the timed-out run observed.
#[derive(Debug)]
struct TimedOut {
    /// The error `submit` returned.
    outcome: Result<(), VkError>,
    /// Whether the context gave the work up.
    abandoned: bool,
    /// From before the submission to `submit` returning.
    returned: Duration,
    /// From before the submission to everything dropped.
    total: Duration,
    /// Validation errors and warnings.
    validation: (u64, u64),
}

/// Submits the endless spin dispatch with `timeout`, then drops everything.
fn spin_past(timeout: Duration) -> TimedOut {
    let ctx = Context::new(&ContextOptions {
        validation: Validation::Standard,
        device: std::env::var("IMSYNTH_DEVICE")
            .ok()
            .filter(|s| !s.is_empty()),
        timeout,
        ..ContextOptions::default()
    })
    .unwrap_or_else(|e| panic!("GPU test needs a Vulkan device with validation layers: {e}"));
    // Pipeline creation (shader compilation) happens before the timed region.
    let pipeline =
        ComputePipeline::new(&ctx, "test.spin", shaders::TEST_SPIN, 1, 8).expect("pipeline");
    let result = Buffer::from_slice(&ctx, "spin.data", &table()).expect("buffer");
    let push: Vec<u8> = [1_000_000_u32, 1_000_000_u32]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let start = Instant::now();
    let mut batch = Batch::new(&ctx, "spin").expect("batch");
    batch
        .dispatch(&pipeline, &[&result], &push, [65535, 16, 1], "test.spin")
        .expect("dispatch");
    let outcome = batch.submit().map(|_| ());
    let returned = start.elapsed();
    let abandoned = ctx.is_abandoned();
    // Dropping everything the GPU may still use must not wait for it either.
    drop(result);
    drop(pipeline);
    let validation = (ctx.validation().errors(), ctx.validation().warnings());
    drop(ctx);
    TimedOut {
        outcome,
        abandoned,
        returned,
        total: start.elapsed(),
        validation,
    }
}

#[test]
fn a_timed_out_dispatch_returns_within_the_timeout_and_a_grace() {
    let timeout = Duration::from_millis(300);
    let bound = timeout + ABANDON_GRACE + Duration::from_secs(4);
    // The run happens on its own thread so that a wait that does not end fails the test (the
    // blocked thread is left behind) instead of hanging it.
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        // The receiver is gone only when the test already failed.
        let _ = send.send(spin_past(timeout));
    });
    let run = receive
        .recv_timeout(bound + Duration::from_secs(10))
        .unwrap_or_else(|_| panic!("the caller was still blocked after {bound:?} + 10 s"));
    eprintln!(
        "timed out after {:?}; everything dropped after {:?}",
        run.returned, run.total
    );
    match run.outcome {
        Err(VkError::Timeout { what, seconds }) => {
            assert_eq!(what, "spin");
            assert!((seconds - timeout.as_secs_f64()).abs() < 1e-9);
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(
        run.abandoned,
        "the work still runs, so the context gave it up"
    );
    assert!(
        run.returned >= timeout,
        "returned after {:?}, before the timeout",
        run.returned
    );
    assert!(
        run.returned < bound,
        "submit returned after {:?}",
        run.returned
    );
    assert!(
        run.total < bound,
        "the caller was blocked for {:?} with a {timeout:?} timeout",
        run.total
    );
    assert_eq!(run.validation, (0, 0), "validation messages");
}

#[test]
fn a_dispatch_within_the_timeout_completes_and_frees_everything() {
    // The same kernel, short (one workgroup, 3000 rounds): no timeout, the context is not
    // abandoned, the result is the recurrence computed on the CPU.
    let ctx = imsynth_tests::gpu_context();
    let pipeline =
        ComputePipeline::new(&ctx, "test.spin", shaders::TEST_SPIN, 1, 8).expect("pipeline");
    let data = table();
    let result = Buffer::from_slice(&ctx, "spin.data", &data).expect("buffer");
    let (outer, inner) = (3_u32, 1000_u32);
    let push: Vec<u8> = [outer, inner]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let mut batch = Batch::new(&ctx, "spin").expect("batch");
    batch
        .dispatch(&pipeline, &[&result], &push, [1, 1, 1], "test.spin")
        .expect("dispatch");
    batch.submit().expect("finishes within the timeout");
    let mut x = 0_u32;
    for _ in 0..outer {
        for j in 0..inner {
            x = data[(x & 255) as usize] ^ x.wrapping_mul(2_654_435_761).wrapping_add(j);
        }
    }
    assert_eq!(result.read::<u32>(257).expect("read")[256], x);
    assert!(!ctx.is_abandoned());
    imsynth_tests::assert_no_validation_messages(&ctx);
}
