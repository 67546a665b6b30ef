//! What the viewer shows: the camera's orbit, the renderer, the shading, the channel and the
//! animation frame, changed by [`Action`]s; and the scene of one drawn frame.

use std::borrow::Cow;
use std::path::PathBuf;

use glam::{DVec2, DVec3};
use imsynth_kernel::orbit::Orbit;
use imsynth_kernel::scene::{Scene, ShadingMode};

use super::channel::Channel;
use super::script::{Action, FrameStep, Pick, PROJECTIONS};
use crate::format::{look_at_camera, ProjectionKind};
use crate::render::Renderer;
use crate::Error;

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
    /// The projection, `None`: the scene's.
    pub projection: Option<ProjectionKind>,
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
            projection: None,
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
            Action::Projection(p) => {
                self.projection = match p {
                    Pick::Set(k) => *k,
                    // The scene's, then each kind of the course.
                    Pick::Next => match self.projection {
                        None => Some(PROJECTIONS[0]),
                        Some(k) => {
                            let i = PROJECTIONS.iter().position(|&q| q == k).unwrap_or(0);
                            PROJECTIONS.get(i + 1).copied()
                        }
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
    /// through the orbited camera with the chosen projection and shading. The scene's own
    /// view is borrowed as it is.
    ///
    /// A chosen projection replaces the scene's camera by the one the scene format builds for
    /// a look-at placement with the same eye, view direction and up, its target at the
    /// pivot's depth ([`look_at_camera`]); the orbit then moves that camera.
    ///
    /// # Errors
    /// A projection that cannot be built for the scene's camera (degenerate placement).
    pub fn scene<'s>(&self, frame_scene: &'s Scene) -> Result<Cow<'s, Scene>, Error> {
        if self.orbit == Orbit::default() && self.shading.is_none() && self.projection.is_none() {
            return Ok(Cow::Borrowed(frame_scene));
        }
        let mut scene = frame_scene.clone();
        let base = match self.projection {
            None => frame_scene.camera.clone(),
            Some(kind) => {
                let view = frame_scene.camera.view;
                let world = view.inverse();
                let eye = world.transform_point3(DVec3::ZERO);
                let forward = world.transform_vector3(-DVec3::Z);
                let up = world.transform_vector3(DVec3::Y);
                let depth = view.transform_point3(self.pivot).z.abs();
                let depth = if depth > 1e-9 { depth } else { 1.0 };
                look_at_camera(
                    eye,
                    eye + forward * depth,
                    up,
                    kind,
                    scene.width,
                    scene.height,
                )?
            }
        };
        scene.camera = self.orbit.camera(&base, self.pivot);
        if let Some(mode) = self.shading {
            for object in &mut scene.objects {
                object.shading = mode;
            }
        }
        Ok(Cow::Owned(scene))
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
            "{}, {}, {shading}, {}, frame {}/{}{}",
            self.renderer.name(),
            self.projection
                .map_or("scene projection", ProjectionKind::name),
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
        assert!(matches!(state.scene(&scene).unwrap(), Cow::Borrowed(s) if *s == scene));
        assert_eq!(state.pivot, imsynth_kernel::orbit::pivot(&scene));
    }

    #[test]
    fn actions_change_the_view_and_reset_restores_the_camera() {
        let (scene, mut state) = state();
        assert_eq!(state.apply(&Action::Orbit(30.0, 10.0)), Effect::None);
        state.apply(&Action::Zoom(2.0));
        let moved = state.scene(&scene).unwrap();
        assert_ne!(moved.camera, scene.camera);
        assert_eq!(moved.camera, state.orbit.camera(&scene.camera, state.pivot));
        assert!((state.orbit.yaw - 30f64.to_radians()).abs() < 1e-12);
        state.apply(&Action::Reset);
        assert_eq!(state.scene(&scene).unwrap().camera, scene.camera);
        state.apply(&Action::Shading(Pick::Set(Some(ShadingMode::Flat))));
        assert!(state
            .scene(&scene)
            .unwrap()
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
    fn projections_cycle_through_the_course_and_come_from_the_file_format() {
        let (scene, mut state) = state();
        let mut seen = Vec::new();
        for _ in 0..8 {
            state.apply(&Action::Projection(Pick::Next));
            seen.push(state.projection);
        }
        let mut expected: Vec<_> = PROJECTIONS.into_iter().map(Some).collect();
        expected.push(None);
        assert_eq!(seen, expected);
        let world = scene.camera.view.inverse();
        let eye = world.transform_point3(DVec3::ZERO);
        for kind in PROJECTIONS {
            state.apply(&Action::Projection(Pick::Set(Some(kind))));
            let camera = state.scene(&scene).unwrap().camera.clone();
            assert_eq!(
                camera.parallel,
                kind != ProjectionKind::Perspective,
                "{kind:?}"
            );
            let depth = scene.camera.view.transform_point3(state.pivot).z.abs();
            let target = eye + world.transform_vector3(-DVec3::Z) * depth;
            let up = world.transform_vector3(DVec3::Y);
            let built = look_at_camera(eye, target, up, kind, scene.width, scene.height).unwrap();
            assert_eq!(camera, built, "{kind:?}");
        }
        // The default scene's camera is a look-at perspective: rebuilt, its view is the same.
        state.apply(&Action::Projection(Pick::Set(Some(
            ProjectionKind::Perspective,
        ))));
        let camera = state.scene(&scene).unwrap().camera.clone();
        assert!(camera.view.abs_diff_eq(scene.camera.view, 1e-9));
        assert!(state.describe().contains("perspective"));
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
