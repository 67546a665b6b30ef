//! `imsynth view`: a window (winit, X11) showing a scene rendered by the GPU kernels every
//! frame, presented by `imsynth_vk::present` (no graphics pipeline). Keys and the mouse (or a
//! `--script`) turn the view state of `imsynth_scene::view`; the title bar shows the frame time
//! and the GPU time of every stage of the last frame. Keys and script format: docs/viewer.md.

use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::time::Instant;

use imsynth_kernel::raytrace::TraceOptions;
use imsynth_scene::format::{default_scene, load_scene, read_text, LoadedScene, Overrides};
use imsynth_scene::io::atomic_write::write_bytes_atomically;
use imsynth_scene::io::exr::{write_exr, ExrMetadata};
use imsynth_scene::render::{Backend, Renderers};
use imsynth_scene::view::script::{parse_script, Action, Event, FrameStep, Pick};
use imsynth_scene::view::state::{Effect, ViewState};
use imsynth_scene::Error;
use imsynth_vk::output::DeviceImage;
use imsynth_vk::present::{surface_extensions, PresentMode, Presenter, Shown};
use imsynth_vk::{Context, ContextOptions, DispatchTime, VkError};
use serde::Serialize;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, ModifiersState, NamedKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle, RawWindowHandle};
use winit::window::{Window, WindowId};

use crate::cli::ViewArgs;

/// Degrees turned per arrow key press, and per pixel dragged with the left button.
const KEY_TURN_DEG: f64 = 5.0;
const DRAG_TURN_DEG: f64 = 0.3;
/// Pivot distances panned per key press with Shift.
const KEY_PAN: f64 = 0.05;
/// Zoom factor per key press or wheel line.
const ZOOM_STEP: f64 = 1.1;
/// Frames drawn unchanged after `wait-stdin` before the viewer says it is waiting (so the
/// held picture is on the screen: earlier presents have completed).
const WAIT_SETTLE_FRAMES: u64 = 3;

/// One drawn frame in `--json-timings`.
#[derive(Serialize)]
struct FrameTiming {
    /// Frames drawn before this one.
    index: u64,
    /// The animation frame.
    frame: u32,
    renderer: &'static str,
    channel: &'static str,
    /// Wall time from the start of the render to the queued present, milliseconds.
    wall_ms: f64,
    /// GPU time of each dispatch of the render, then of the present's conversion and copy.
    stages: Vec<StageTiming>,
}

#[derive(Serialize)]
struct StageTiming {
    label: String,
    gpu_ms: f64,
}

/// Runs `imsynth view`.
///
/// # Errors
/// A bad script or scene (65, 2), no display or no surface support (69), a Vulkan failure, a
/// screenshot or timing file that cannot be written (74).
pub fn view(args: &ViewArgs) -> Result<(), Error> {
    let events = match &args.script {
        Some(path) => {
            let text = read_text(path, "read")?;
            parse_script(&text)
                .map_err(|e| Error::Request(format!("script '{}': {e}", path.display())))?
        }
        None => Vec::new(),
    };
    let loaded = match &args.scene {
        Some(path) => load_scene(path, &Overrides::default())?,
        None => default_scene(&Overrides::default())?,
    };
    for w in &loaded.warnings {
        eprintln!("imsynth: warning: {w}");
    }
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(VkError::NoSurface("no display (DISPLAY is not set)".into()).into());
    }
    let event_loop = EventLoop::new()
        .map_err(|e| VkError::NoSurface(format!("cannot open the display: {e}")))?;
    let display = event_loop
        .display_handle()
        .map_err(|e| VkError::NoSurface(format!("no display handle: {e}")))?
        .as_raw();
    let mut options = ContextOptions::from_env()?;
    if let Some(d) = &args.device {
        options.device = Some(d.clone());
    }
    options.surface_extensions = surface_extensions(display)?;
    let ctx = Context::new(&options)?;
    let renderers = Renderers::new(Some(&ctx));
    let (device, driver) = renderers.device(args.renderer.into(), Backend::Gpu);
    println!("device: {device} (driver: {driver})");
    let meta = ExrMetadata {
        device,
        driver,
        scene_hash: loaded.source_hash,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    let state = ViewState::new(
        &loaded.scene,
        args.renderer.into(),
        loaded.animation.clock.frames,
    );
    let stdin = events
        .iter()
        .any(|e| e.action == Action::WaitStdin)
        .then(stdin_lines);
    let mut app = App {
        presenter: None,
        window: None,
        ctx: &ctx,
        renderers,
        loaded: &loaded,
        meta,
        trace: args.trace.options(),
        present: args.present.into(),
        state,
        events,
        next_event: 0,
        exit_after: args.exit_after,
        drawn: 0,
        waiting: None,
        stdin,
        last: None,
        present_stages: Vec::new(),
        timings: Vec::new(),
        keep_timings: args.json_timings.is_some(),
        screenshots: 0,
        modifiers: ModifiersState::empty(),
        drag: None,
        cursor: None,
        error: None,
    };
    event_loop.set_control_flow(ControlFlow::Poll);
    let run = event_loop.run_app(&mut app);
    let App {
        mut error,
        mut timings,
        mut presenter,
        window,
        renderers,
        last,
        ..
    } = app;
    if let (None, Some(p)) = (&error, &mut presenter) {
        match p.finish() {
            Ok(()) => add_present_stages(&mut timings, p.take_timings()),
            Err(e) => error = Some(e.into()),
        }
    }
    // Reverse order: the swapchain and surface before the window, the renderers' pipelines
    // and buffers, all before the context.
    drop(presenter);
    drop(last);
    drop(window);
    drop(renderers);
    if let Some(e) = error {
        return Err(e);
    }
    run.map_err(|e| Error::Internal(format!("the window's event loop failed: {e}")))?;
    let counters = ctx.validation();
    if counters.errors() > 0 || counters.warnings() > 0 {
        return Err(Error::Internal(format!(
            "the Vulkan validation layer reported {} error(s) and {} warning(s); first: {}",
            counters.errors(),
            counters.warnings(),
            counters.first_message().unwrap_or_default()
        )));
    }
    if let Some(path) = &args.json_timings {
        let json = serde_json::to_vec_pretty(&timings)
            .map_err(|e| Error::Internal(format!("timings to JSON: {e}")))?;
        write_bytes_atomically(path, &json)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Prints the X window's id and the position of its inside on the screen (for screenshots of
/// it: `xwd -id`, or a crop of the screen): `window: 0xID at X,Y`.
fn window_line(window: &Window, handle: RawWindowHandle) {
    let id = match handle {
        RawWindowHandle::Xlib(h) => u64::from(h.window as u32),
        RawWindowHandle::Xcb(h) => u64::from(h.window.get()),
        _ => return,
    };
    let at = window.inner_position().unwrap_or_default();
    println!("window: 0x{id:x} at {},{}", at.x, at.y);
}

/// Appends the present's GPU stages to the frames they belong to (their tags are frame
/// indices; `timings` is empty without `--json-timings`).
fn add_present_stages(timings: &mut [FrameTiming], done: Vec<(u64, Vec<DispatchTime>)>) {
    for (index, stages) in done {
        if let Some(frame) = timings.get_mut(index as usize) {
            frame.stages.extend(stages.iter().map(stage_timing));
        }
    }
}

fn stage_timing(s: &DispatchTime) -> StageTiming {
    StageTiming {
        label: s.label.clone(),
        gpu_ms: s.duration_ns * 1e-6,
    }
}

/// A thread forwarding stdin's lines (ending with its end of file); used by `wait-stdin`.
fn stdin_lines() -> Receiver<()> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::stdin().lines() {
            if line.is_err() || send.send(()).is_err() {
                break;
            }
        }
    });
    receive
}

/// Where `wait-stdin` stands: frames drawn since it began, whether it was announced.
struct Waiting {
    held: u64,
    announced: bool,
}

/// The window, its presenter and the view; fields drop in order (presenter before window).
struct App<'c> {
    presenter: Option<Presenter<'c>>,
    window: Option<Window>,
    ctx: &'c Context,
    renderers: Renderers<'c>,
    loaded: &'c LoadedScene,
    meta: ExrMetadata,
    trace: TraceOptions,
    present: PresentMode,
    state: ViewState,
    events: Vec<Event>,
    next_event: usize,
    exit_after: Option<u64>,
    drawn: u64,
    waiting: Option<Waiting>,
    stdin: Option<Receiver<()>>,
    /// The last frame presented, for a screenshot key.
    last: Option<Rc<DeviceImage<'c>>>,
    /// The GPU stages of the last frame whose present finished, for the title bar.
    present_stages: Vec<DispatchTime>,
    timings: Vec<FrameTiming>,
    keep_timings: bool,
    screenshots: u32,
    modifiers: ModifiersState,
    drag: Option<MouseButton>,
    cursor: Option<(f64, f64)>,
    error: Option<Error>,
}

impl App<'_> {
    /// Stops the loop with `error` (reported after the window is closed).
    fn fail(&mut self, event_loop: &ActiveEventLoop, error: Error) {
        if self.error.is_none() {
            self.error = Some(error);
        }
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), Error> {
        let scene = &self.loaded.scene;
        let attributes = Window::default_attributes()
            .with_title("imsynth view")
            .with_inner_size(PhysicalSize::new(scene.width, scene.height))
            .with_resizable(true);
        let window = event_loop
            .create_window(attributes)
            .map_err(|e| VkError::NoSurface(format!("cannot open a window: {e}")))?;
        let no_handle = |e| VkError::NoSurface(format!("no window handle: {e}"));
        let display = window.display_handle().map_err(no_handle)?.as_raw();
        let handle = window.window_handle().map_err(no_handle)?.as_raw();
        let size = window.inner_size();
        // SAFETY: the window outlives the presenter (dropped first, see `view`).
        let presenter = unsafe {
            Presenter::new(
                self.ctx,
                display,
                handle,
                [size.width, size.height],
                self.present,
            )
        }?;
        if presenter.present_mode() != self.present {
            eprintln!(
                "imsynth: warning: present mode {} is not supported here; using fifo",
                self.present.name()
            );
        }
        window_line(&window, handle);
        self.window = Some(window);
        self.presenter = Some(presenter);
        Ok(())
    }

    /// Applies the script's events due now (none while waiting on stdin).
    fn run_script(&mut self) -> Vec<Effect> {
        let mut effects = Vec::new();
        while self.waiting.is_none() {
            let Some(event) = self.events.get(self.next_event) else {
                break;
            };
            if event.frame > self.drawn {
                break;
            }
            let action = event.action.clone();
            self.next_event += 1;
            let effect = self.state.apply(&action);
            if effect == Effect::WaitStdin {
                self.waiting = Some(Waiting {
                    held: 0,
                    announced: false,
                });
            }
            effects.push(effect);
        }
        effects
    }

    /// Renders and presents one frame; `Ok(false)` when the window should close.
    fn draw(&mut self) -> Result<bool, Error> {
        let mut effects = self.run_script();
        if let Some(waiting) = &mut self.waiting {
            if waiting.held >= WAIT_SETTLE_FRAMES && !waiting.announced {
                println!("waiting for stdin");
                waiting.announced = true;
            }
            let resumed = match &self.stdin {
                Some(lines) => !matches!(lines.try_recv(), Err(TryRecvError::Empty)),
                None => true,
            };
            if waiting.announced && resumed {
                self.waiting = None;
                effects.extend(self.run_script());
            }
        }
        let mut shots = Vec::new();
        for effect in effects {
            match effect {
                Effect::None | Effect::WaitStdin => {}
                Effect::Exit => return Ok(false),
                Effect::Resize(w, h) => {
                    if let Some(window) = &self.window {
                        if let Some(size) = window.request_inner_size(PhysicalSize::new(w, h)) {
                            self.resized(size);
                        }
                    }
                }
                Effect::Screenshot(path) => shots.push(path),
            }
        }
        let started = Instant::now();
        let loaded = self.loaded;
        let frame = self.renderers.frame_scene(
            &loaded.scene,
            &loaded.animation,
            self.state.frame,
            Backend::Gpu,
        )?;
        let scene = self.state.scene(&frame)?;
        let image = Rc::new(self.renderers.render_to_device(
            &scene,
            self.state.renderer,
            &self.trace,
        )?);
        let Some(presenter) = &mut self.presenter else {
            return Ok(true);
        };
        let shown = presenter.present(Rc::clone(&image), self.state.channel, self.drawn)?;
        let wall_ms = started.elapsed().as_secs_f64() * 1e3;
        let done = presenter.take_timings();
        for path in shots {
            self.screenshot(&path, &image)?;
        }
        if let Some((_, stages)) = done.last() {
            self.present_stages.clone_from(stages);
        }
        add_present_stages(&mut self.timings, done);
        if shown == Shown::Skipped {
            return Ok(true);
        }
        self.title(wall_ms, &image.timings);
        if self.keep_timings {
            self.timings.push(FrameTiming {
                index: self.drawn,
                frame: self.state.frame,
                renderer: self.state.renderer.name(),
                channel: self.state.channel.name(),
                wall_ms,
                stages: image.timings.iter().map(stage_timing).collect(),
            });
        }
        self.last = Some(image);
        self.drawn += 1;
        if let Some(waiting) = &mut self.waiting {
            waiting.held += 1;
        }
        self.state.advance();
        let errors = self.ctx.validation().errors();
        if errors > 0 {
            return Err(Error::Internal(format!(
                "the Vulkan validation layer reported {errors} error(s); first: {}",
                self.ctx.validation().first_message().unwrap_or_default()
            )));
        }
        Ok(self.exit_after.is_none_or(|n| self.drawn < n))
    }

    fn title(&self, wall_ms: f64, stages: &[DispatchTime]) {
        let Some(window) = &self.window else {
            return;
        };
        let gpu: Vec<String> = stages
            .iter()
            .chain(&self.present_stages)
            .map(|s| format!("{} {:.2}", s.label, s.duration_ns * 1e-6))
            .collect();
        window.set_title(&format!(
            "imsynth view: {} | {wall_ms:.1} ms | GPU ms: {}",
            self.state.describe(),
            gpu.join(", ")
        ));
    }

    /// Reads `image` back and writes it as an EXR, as `imsynth render` would.
    fn screenshot(&self, path: &Path, image: &DeviceImage<'_>) -> Result<(), Error> {
        write_exr(path, &image.read()?, &self.meta)?;
        println!("wrote {}", path.display());
        Ok(())
    }

    fn resized(&mut self, size: PhysicalSize<u32>) {
        if let Some(presenter) = &mut self.presenter {
            presenter.resize([size.width, size.height]);
        }
    }

    /// The action of a key, if it has one.
    fn key_action(&mut self, key: &KeyEvent) -> Option<Action> {
        let shift = self.modifiers.shift_key();
        let turn_or_pan = |yaw: f64, pitch: f64| {
            if shift {
                Action::Pan(yaw * KEY_PAN, pitch * KEY_PAN)
            } else {
                Action::Orbit(yaw * KEY_TURN_DEG, pitch * KEY_TURN_DEG)
            }
        };
        Some(match &key.logical_key {
            Key::Named(NamedKey::ArrowLeft) => turn_or_pan(-1.0, 0.0),
            Key::Named(NamedKey::ArrowRight) => turn_or_pan(1.0, 0.0),
            Key::Named(NamedKey::ArrowUp) => turn_or_pan(0.0, 1.0),
            Key::Named(NamedKey::ArrowDown) => turn_or_pan(0.0, -1.0),
            Key::Named(NamedKey::PageUp) => Action::Zoom(ZOOM_STEP),
            Key::Named(NamedKey::PageDown) => Action::Zoom(1.0 / ZOOM_STEP),
            Key::Named(NamedKey::Tab) => Action::Renderer(Pick::Next),
            Key::Named(NamedKey::Space) => Action::Play(None),
            Key::Named(NamedKey::Escape) => Action::Exit,
            Key::Named(NamedKey::F12) => Action::Screenshot(self.next_screenshot()),
            Key::Character(c) => match c.as_str() {
                "+" | "=" => Action::Zoom(ZOOM_STEP),
                "-" => Action::Zoom(1.0 / ZOOM_STEP),
                "r" | "R" => Action::Reset,
                "t" | "T" => Action::Renderer(Pick::Next),
                "m" | "M" => Action::Shading(Pick::Next),
                "o" | "O" => Action::Projection(Pick::Next),
                "c" | "C" => Action::Channel(Pick::Next),
                "." => Action::Frame(FrameStep::Next),
                "," => Action::Frame(FrameStep::Prev),
                "p" | "P" => Action::Screenshot(self.next_screenshot()),
                "q" | "Q" => Action::Exit,
                _ => return None,
            },
            _ => return None,
        })
    }

    /// `imsynth-view-NNNN.exr` in the working folder, numbered from 1 per run.
    fn next_screenshot(&mut self) -> PathBuf {
        self.screenshots += 1;
        PathBuf::from(format!("imsynth-view-{:04}.exr", self.screenshots))
    }

    /// Applies an action from a key or the mouse; the effects of screenshots and exits happen
    /// at once (on the last frame drawn).
    fn user(&mut self, event_loop: &ActiveEventLoop, action: &Action) {
        match self.state.apply(action) {
            Effect::Exit => event_loop.exit(),
            Effect::Screenshot(path) => {
                let result = match &self.last {
                    Some(image) => self.screenshot(&path, image),
                    None => Ok(()),
                };
                if let Err(e) = result {
                    eprintln!("imsynth: warning: screenshot not written: {e}");
                }
            }
            Effect::None | Effect::Resize(..) | Effect::WaitStdin => {}
        }
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.open(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => self.resized(size),
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if let Some(action) = self.key_action(&event) {
                    self.user(event_loop, &action);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some(button);
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let (Some(button), Some((x0, y0))) = (self.drag, self.cursor) {
                    let (dx, dy) = (x - x0, y - y0);
                    let height = self
                        .window
                        .as_ref()
                        .map_or(1.0, |w| f64::from(w.inner_size().height.max(1)));
                    let action = match button {
                        MouseButton::Left => Action::Orbit(dx * DRAG_TURN_DEG, dy * DRAG_TURN_DEG),
                        _ => Action::Pan(dx / height, -dy / height),
                    };
                    self.user(event_loop, &action);
                }
                self.cursor = Some((x, y));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.user(event_loop, &Action::Zoom(ZOOM_STEP.powf(lines)));
            }
            WindowEvent::RedrawRequested => {
                let empty = self
                    .window
                    .as_ref()
                    .is_some_and(|w| w.inner_size().width == 0 || w.inner_size().height == 0);
                if empty {
                    return;
                }
                match self.draw() {
                    Ok(true) => {}
                    Ok(false) => event_loop.exit(),
                    Err(e) => self.fail(event_loop, e),
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        // Draw continuously, except while the window has no area (minimised): then wait for
        // the next event (a resize).
        let Some(window) = &self.window else {
            return;
        };
        let size = window.inner_size();
        if size.width == 0 || size.height == 0 {
            event_loop.set_control_flow(ControlFlow::Wait);
        } else {
            event_loop.set_control_flow(ControlFlow::Poll);
            window.request_redraw();
        }
    }
}
