//! The viewer's presenter (`imsynth_vk::present::Presenter`) on a real X window of its own
//! Xvfb, through a period without window area (what `imsynth view` passes on from winit's
//! `Resized(0 x 0)` when a window is minimised; an X server never reports one, so the test
//! gives the presenter that size itself): the frames are skipped, nothing is submitted, the
//! swapchain is kept, and once the window has an area again frames are presented, with
//! synchronization validation on and silent. Its own test binary, since it sets `DISPLAY`
//! for winit.

mod common;

use std::rc::Rc;
use std::time::Duration;

use common::scratch;
use common::xvfb::Xvfb;
use imsynth_kernel::framebuffer::Channel;
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_scene::format::{default_scene, Overrides};
use imsynth_scene::render::{Renderer, Renderers};
use imsynth_vk::present::{surface_extensions, PresentMode, Presenter, Shown};
use imsynth_vk::{Context, ContextOptions, Validation};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::pump_events::EventLoopExtPumpEvents;
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

const SIZE: [u32; 2] = [24, 16];

/// Opens one window when the event loop starts.
#[derive(Default)]
struct Opener {
    window: Option<Window>,
}

impl ApplicationHandler for Opener {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            let attributes =
                Window::default_attributes().with_inner_size(PhysicalSize::new(SIZE[0], SIZE[1]));
            self.window = Some(event_loop.create_window(attributes).unwrap());
        }
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, _: WindowEvent) {}
}

#[test]
fn frames_without_window_area_are_skipped_and_the_swapchain_is_kept() {
    let x = Xvfb::start(scratch("view", "zero_area"));
    // This binary's only test: winit opens the display named by DISPLAY.
    std::env::set_var("DISPLAY", &x.display);
    let mut event_loop = EventLoop::builder().with_any_thread(true).build().unwrap();
    let mut opener = Opener::default();
    for _ in 0..100 {
        if opener.window.is_some() {
            break;
        }
        let _ = event_loop.pump_app_events(Some(Duration::from_millis(10)), &mut opener);
    }
    let window = opener.window.as_ref().expect("the window opened");
    let display = window.display_handle().unwrap().as_raw();
    let handle = window.window_handle().unwrap().as_raw();
    let mut options = ContextOptions::from_env().unwrap();
    options.validation = Validation::Sync;
    options.timeout = Duration::from_secs(600);
    options.surface_extensions = surface_extensions(display).unwrap();
    let ctx = Context::new(&options).unwrap();
    let overrides = Overrides {
        width: Some(SIZE[0]),
        height: Some(SIZE[1]),
        ..Overrides::default()
    };
    let scene = default_scene(&overrides).unwrap().scene;
    let renderers = Renderers::new(Some(&ctx));
    let render = || {
        Rc::new(
            renderers
                .render_to_device(&scene, Renderer::Zbuffer, &TraceOptions::default())
                .unwrap(),
        )
    };
    // SAFETY: the window outlives the presenter (declared before it, dropped after it).
    let mut presenter =
        unsafe { Presenter::new(&ctx, display, handle, SIZE, PresentMode::Fifo) }.unwrap();
    assert_eq!(presenter.extent(), SIZE);
    assert_eq!(
        presenter.present(render(), Channel::Id, 0).unwrap(),
        Shown::Presented
    );
    presenter.resize([0, 0]);
    for tag in 1..=3 {
        assert_eq!(
            presenter.present(render(), Channel::Colour, tag).unwrap(),
            Shown::Skipped,
            "no area, no frame"
        );
        assert_eq!(presenter.extent(), SIZE, "the swapchain is kept meanwhile");
    }
    presenter.resize(SIZE);
    for tag in 4..=5 {
        assert_eq!(
            presenter.present(render(), Channel::Colour, tag).unwrap(),
            Shown::Presented
        );
    }
    presenter.finish().unwrap();
    let done = presenter.take_timings();
    let tags: Vec<u64> = done.iter().map(|(tag, _)| *tag).collect();
    assert_eq!(
        tags,
        [0, 4, 5],
        "nothing submitted while the window had no area"
    );
    for (tag, stages) in &done {
        let labels: Vec<&str> = stages.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["present.channel", "present.copy"], "frame {tag}");
    }
    drop(presenter);
    let v = ctx.validation();
    assert_eq!(
        (v.errors(), v.warnings()),
        (0, 0),
        "validation: {}",
        v.first_message().unwrap_or_default()
    );
}
