//! What the viewer shows: the camera's orbit, the renderer, the shading, the channel and the
//! animation frame, changed by [`Action`]s; and the scene of one drawn frame.

use std::borrow::Cow;
use std::path::PathBuf;

use glam::{DVec2, DVec3};
use imsynth_kernel::orbit::Orbit;
use imsynth_kernel::scene::{Scene, ShadingMode};

use super::channel::Channel;
use super::script::{Action, FrameStep, Pick};
use crate::render::Renderer;

/// What an action asks of the window (the rest only changes the state).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Effect {
    /// Nothing beyond the state.
    None,
    /// Resize the window.
    Resize(u32, u32),
    /// Write the current frame's EXR.
    Screenshot(PathBuf),
    /// Keep drawing until stdin has a line.
    WaitStdin,
    /// Close and exit 0.
    Exit,
}

/// The viewer's state.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// The camera's orbit about [`ViewState::pivot`].
    pub orbit: Orbit,
    /// The pivot (world space).
    pub pivot: DVec3,
    /// The renderer.
    pub renderer: Renderer,
    /// Shading of every object, `None`: the scene's.
    pub shading: Option<ShadingMode>,
    /// The channel shown.
    pub channel: Channel,
    /// The animation frame.
    pub frame: u32,
    /// How many frames the master clock has (at least 1).
    pub frames: u32,
    /// Whether each drawn frame advances the animation.
    pub playing: bool,
}

/// The shading cycle of the viewer's key: the scene's, then each mode.
const SHADINGS: [Option<ShadingMode>; 4] = [
    None,
    Some(ShadingMode::Flat),
    Some(ShadingMode::Gouraud),
    Some(ShadingMode::Phong),
];

impl ViewState {
    /// The scene's own view: no orbit (about the centre of `scene`'s bounds), its shading,
    /// colour, frame 0 of `frames`, paused.
    #[must_use]
    pub fn new(scene: &Scene, renderer: Renderer, frames: u32) -> Self {
        Self {
            orbit: Orbit::default(),
            pivot: imsynth_kernel::orbit::pivot(scene),
            renderer,
            shading: None,
            channel: Channel::Colour,
            frame: 0,
            frames: frames.max(1),
            playing: false,
        }
    }

    /// Applies `action`; returns what the window must do.
    pub fn apply(&mut self, action: &Action) -> Effect {
        match action {
            Action::Orbit(yaw, pitch) => self.orbit.rotate(yaw.to_radians(), pitch.to_radians()),
            Action::Pan(dx, dy) => self.orbit.pan += DVec2::new(*dx, *dy),
            Action::Zoom(f) => self.orbit.scale(*f),
            Action::Reset => self.orbit = Orbit::default(),
            Action::Renderer(p) => {
                self.renderer = match p {
                    Pick::Set(r) => *r,
                    Pick::Next => match self.renderer {
                        Renderer::Zbuffer => Renderer::Raytrace,
                        Renderer::Raytrace => Renderer::Zbuffer,
                    },
                }
            }
            Action::Shading(p) => {
                self.shading = match p {
                    Pick::Set(s) => *s,
                    Pick::Next => {
                        let i = SHADINGS
                            .iter()
                            .position(|s| *s == self.shading)
                            .unwrap_or(0);
                        SHADINGS[(i + 1) % SHADINGS.len()]
                    }
                }
            }
            Action::Channel(p) => {
                self.channel = match p {
                    Pick::Set(c) => *c,
                    Pick::Next => self.channel.next(),
                }
            }
            Action::Frame(step) => {
                self.frame = match step {
                    FrameStep::Next => (self.frame + 1) % self.frames,
                    FrameStep::Prev => (self.frame + self.frames - 1) % self.frames,
                    FrameStep::At(n) => n % self.frames,
                }
            }
            Action::Play(on) => self.playing = on.unwrap_or(!self.playing),
            Action::Resize(w, h) => return Effect::Resize(*w, *h),
            Action::Screenshot(path) => return Effect::Screenshot(path.clone()),
            Action::WaitStdin => return Effect::WaitStdin,
            Action::Exit => return Effect::Exit,
        }
        Effect::None
    }

    /// After a frame is drawn: the next animation frame when playing.
    pub fn advance(&mut self) {
        if self.playing {
            self.frame = (self.frame + 1) % self.frames;
        }
    }

    /// The scene to render: `frame_scene` (the current animation frame of the scene) seen
    /// through the orbited camera with the chosen shading. The scene's own view is
    /// borrowed as it is.
    #[must_use]
    pub fn scene<'s>(&self, frame_scene: &'s Scene) -> Cow<'s, Scene> {
        if self.orbit == Orbit::default() && self.shading.is_none() {
            return Cow::Borrowed(frame_scene);
        }
        let mut scene = frame_scene.clone();
        scene.camera = self.orbit.camera(&frame_scene.camera, self.pivot);
        if let Some(mode) = self.shading {
            for object in &mut scene.objects {
                object.shading = mode;
            }
        }
        Cow::Owned(scene)
    }

    /// The title bar's description: renderer, shading, channel and frame.
    #[must_use]
    pub fn describe(&self) -> String {
        let shading = match self.shading {
            None => "scene shading",
            Some(ShadingMode::Flat) => "flat",
            Some(ShadingMode::Gouraud) => "gouraud",
            Some(ShadingMode::Phong) => "phong",
        };
        format!(
            "{}, {shading}, {}, frame {}/{}{}",
            self.renderer.name(),
            self.channel.name(),
            self.frame,
            self.frames,
            if self.playing { " (playing)" } else { "" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{default_scene, Overrides};

    fn state() -> (Scene, ViewState) {
        let scene = default_scene(&Overrides::default()).unwrap().scene;
        let state = ViewState::new(&scene, Renderer::Zbuffer, 3);
        (scene, state)
    }

    #[test]
    fn the_initial_view_is_the_scene_itself() {
        let (scene, state) = state();
        assert!(matches!(state.scene(&scene), Cow::Borrowed(s) if *s == scene));
        assert_eq!(state.pivot, imsynth_kernel::orbit::pivot(&scene));
    }

    #[test]
    fn actions_change_the_view_and_reset_restores_the_camera() {
        let (scene, mut state) = state();
        assert_eq!(state.apply(&Action::Orbit(30.0, 10.0)), Effect::None);
        state.apply(&Action::Zoom(2.0));
        let moved = state.scene(&scene);
        assert_ne!(moved.camera, scene.camera);
        assert_eq!(moved.camera, state.orbit.camera(&scene.camera, state.pivot));
        assert!((state.orbit.yaw - 30f64.to_radians()).abs() < 1e-12);
        state.apply(&Action::Reset);
        assert_eq!(state.scene(&scene).camera, scene.camera);
        state.apply(&Action::Shading(Pick::Set(Some(ShadingMode::Flat))));
        assert!(state
            .scene(&scene)
            .objects
            .iter()
            .all(|o| o.shading == ShadingMode::Flat));
    }

    #[test]
    fn cycles_wrap() {
        let (_, mut state) = state();
        state.apply(&Action::Renderer(Pick::Next));
        assert_eq!(state.renderer, Renderer::Raytrace);
        state.apply(&Action::Renderer(Pick::Next));
        assert_eq!(state.renderer, Renderer::Zbuffer);
        let mut seen = Vec::new();
        for _ in 0..4 {
            state.apply(&Action::Shading(Pick::Next));
            seen.push(state.shading);
        }
        assert_eq!(seen, [SHADINGS[1], SHADINGS[2], SHADINGS[3], SHADINGS[0]]);
        state.apply(&Action::Frame(FrameStep::Prev));
        assert_eq!(state.frame, 2);
        state.apply(&Action::Frame(FrameStep::Next));
        assert_eq!(state.frame, 0);
        state.apply(&Action::Frame(FrameStep::At(7)));
        assert_eq!(state.frame, 1);
        state.advance();
        assert_eq!(state.frame, 1, "paused");
        state.apply(&Action::Play(None));
        state.advance();
        state.advance();
        assert_eq!(state.frame, 0);
        assert!(state.describe().contains("frame 0/3 (playing)"));
    }

    #[test]
    fn window_actions_become_effects() {
        let (_, mut state) = state();
        let before = state.clone();
        assert_eq!(state.apply(&Action::Resize(5, 6)), Effect::Resize(5, 6));
        assert_eq!(
            state.apply(&Action::Screenshot("a.exr".into())),
            Effect::Screenshot("a.exr".into())
        );
        assert_eq!(state.apply(&Action::WaitStdin), Effect::WaitStdin);
        assert_eq!(state.apply(&Action::Exit), Effect::Exit);
        assert_eq!(state, before);
    }
}
