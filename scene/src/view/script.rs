//! The viewer's actions (what its keys and mouse do) and the script format that replays them
//! (`imsynth view --script FILE`, docs/viewer.md).
//!
//! A script is text, one event a line: `FRAME ACTION [ARGUMENTS]`, where `FRAME` is the number
//! of frames drawn before the action applies (non-decreasing down the file); `#` starts a
//! comment and blank lines are ignored. Actions:
//!
//! | action | arguments | does |
//! | --- | --- | --- |
//! | `orbit` | `YAW PITCH` (degrees) | turn the camera about the pivot |
//! | `pan` | `DX DY` (pivot distances) | shift the view |
//! | `zoom` | `FACTOR` (> 0) | magnify |
//! | `reset` | | back to the scene's camera |
//! | `renderer` | `zbuffer`, `raytrace` or `next` | switch renderer |
//! | `projection` | a `camera.projection` name, `scene` or `next` | projection (`scene`: the file's) |
//! | `shading` | `flat`, `gouraud`, `phong`, `scene` or `next` | shading of every object (`scene`: the file's) |
//! | `channel` | `colour`, `depth`, `normal`, `id`, `prim` or `next` | channel shown |
//! | `frame` | `next`, `prev` or `N` | animation frame (wraps) |
//! | `play` | `on`, `off` or `toggle` | advance a frame per frame drawn |
//! | `resize` | `W H` | resize the window |
//! | `screenshot` | `PATH` (.exr) | write the current frame's EXR |
//! | `wait-stdin` | | keep drawing, unchanged, until a line (or end of file) on stdin |
//! | `exit` | | close the window and exit 0 |

use std::path::PathBuf;

use imsynth_kernel::scene::ShadingMode;

use crate::format::ProjectionKind;

use super::channel::Channel;
use crate::render::Renderer;

/// A choice that is set or stepped to the next value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick<T> {
    /// This value.
    Set(T),
    /// The next in the cycle.
    Next,
}

/// Which animation frame to show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameStep {
    /// One frame on (wrapping).
    Next,
    /// One frame back (wrapping).
    Prev,
    /// Frame `N` (taken mod the clock's frames).
    At(u32),
}

/// One thing the viewer can be told to do, by a key, the mouse or a script line.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Turn by (yaw, pitch) degrees.
    Orbit(f64, f64),
    /// Pan by (dx, dy) pivot distances.
    Pan(f64, f64),
    /// Zoom by a factor.
    Zoom(f64),
    /// Back to the scene's camera.
    Reset,
    /// The renderer.
    Renderer(Pick<Renderer>),
    /// The projection; `Set(None)` is the scene's own.
    Projection(Pick<Option<ProjectionKind>>),
    /// Shading of every object; `Set(None)` is the scene's own.
    Shading(Pick<Option<ShadingMode>>),
    /// The channel shown.
    Channel(Pick<Channel>),
    /// The animation frame.
    Frame(FrameStep),
    /// Playing the animation: `Some(on)` or `None` to toggle.
    Play(Option<bool>),
    /// Resize the window to (width, height).
    Resize(u32, u32),
    /// Write the current frame's EXR.
    Screenshot(PathBuf),
    /// Keep drawing until stdin has a line.
    WaitStdin,
    /// Close and exit 0.
    Exit,
}

/// One script line: `action` applies once `frame` frames have been drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Frames drawn before the action.
    pub frame: u64,
    /// The action.
    pub action: Action,
}

/// A script line that does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct ScriptError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

fn shading_name(name: &str) -> Option<Option<ShadingMode>> {
    Some(match name {
        "scene" => None,
        "flat" => Some(ShadingMode::Flat),
        "gouraud" => Some(ShadingMode::Gouraud),
        "phong" => Some(ShadingMode::Phong),
        _ => return None,
    })
}

/// Every projection kind, in the order the viewer's key cycles them.
pub const PROJECTIONS: [ProjectionKind; 7] = [
    ProjectionKind::Perspective,
    ProjectionKind::Orthographic,
    ProjectionKind::Isometric,
    ProjectionKind::Dimetric,
    ProjectionKind::Trimetric,
    ProjectionKind::Cavalier,
    ProjectionKind::Cabinet,
];

/// What `projection` takes, for its error message.
const PROJECTION_WORDS: &str =
    "perspective, orthographic, isometric, dimetric, trimetric, cavalier, cabinet, scene or next";

fn projection_name(name: &str) -> Option<Option<ProjectionKind>> {
    if name == "scene" {
        return Some(None);
    }
    PROJECTIONS.into_iter().find(|k| k.name() == name).map(Some)
}

fn renderer_name(name: &str) -> Option<Renderer> {
    [Renderer::Zbuffer, Renderer::Raytrace]
        .into_iter()
        .find(|r| r.name() == name)
}

fn pick<T>(word: &str, parse: impl Fn(&str) -> Option<T>) -> Option<Pick<T>> {
    if word == "next" {
        Some(Pick::Next)
    } else {
        parse(word).map(Pick::Set)
    }
}

/// Parses one action (the words after the frame number).
fn action(words: &[&str]) -> Result<Action, String> {
    let (&name, args) = words.split_first().ok_or("missing action")?;
    let number = |i: usize| -> Result<f64, String> {
        let w = args.get(i).ok_or(format!("{name}: missing argument"))?;
        w.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or(format!("{name}: '{w}' is not a finite number"))
    };
    let size = |i: usize| -> Result<u32, String> {
        let w = args.get(i).ok_or(format!("{name}: missing argument"))?;
        w.parse::<u32>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or(format!("{name}: '{w}' is not a positive integer"))
    };
    let word = || args.first().copied().unwrap_or("");
    let bad = |what: &str| format!("{name}: '{}' is not {what}", word());
    let expect = |n: usize| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!("{name} takes {n} argument(s), got {}", args.len()))
        }
    };
    let parsed = match name {
        "orbit" => Action::Orbit(number(0)?, number(1)?),
        "pan" => Action::Pan(number(0)?, number(1)?),
        "zoom" => {
            let f = number(0)?;
            if f <= 0.0 {
                return Err(format!("zoom: factor {f} is not > 0"));
            }
            Action::Zoom(f)
        }
        "reset" => Action::Reset,
        "renderer" => Action::Renderer(
            pick(word(), renderer_name).ok_or_else(|| bad("zbuffer, raytrace or next"))?,
        ),
        "projection" => {
            Action::Projection(pick(word(), projection_name).ok_or_else(|| bad(PROJECTION_WORDS))?)
        }
        "shading" => Action::Shading(
            pick(word(), shading_name).ok_or_else(|| bad("flat, gouraud, phong, scene or next"))?,
        ),
        "channel" => Action::Channel(
            pick(word(), Channel::from_name)
                .ok_or_else(|| bad("colour, depth, normal, id, prim or next"))?,
        ),
        "frame" => Action::Frame(match word() {
            "next" => FrameStep::Next,
            "prev" => FrameStep::Prev,
            w => FrameStep::At(w.parse().map_err(|_| bad("next, prev or a frame number"))?),
        }),
        "play" => Action::Play(match word() {
            "on" => Some(true),
            "off" => Some(false),
            "toggle" => None,
            _ => return Err(bad("on, off or toggle")),
        }),
        "resize" => Action::Resize(size(0)?, size(1)?),
        "screenshot" => {
            let path = PathBuf::from(word());
            if !path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
            {
                return Err(bad("an .exr path"));
            }
            Action::Screenshot(path)
        }
        "wait-stdin" => Action::WaitStdin,
        "exit" => Action::Exit,
        _ => return Err(format!("unknown action '{name}'")),
    };
    let arity = match parsed {
        Action::Orbit(..) | Action::Pan(..) | Action::Resize(..) => 2,
        Action::Reset | Action::WaitStdin | Action::Exit => 0,
        _ => 1,
    };
    expect(arity)?;
    Ok(parsed)
}

/// Parses a script (see the module documentation).
///
/// # Errors
/// The first line that does not parse, or whose frame is before the previous line's.
pub fn parse_script(text: &str) -> Result<Vec<Event>, ScriptError> {
    let mut events: Vec<Event> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let err = |reason: String| ScriptError {
            line: i + 1,
            reason,
        };
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let frame: u64 = words[0]
            .parse()
            .map_err(|_| err(format!("'{}' is not a frame number", words[0])))?;
        if let Some(last) = events.last() {
            if frame < last.frame {
                return Err(err(format!(
                    "frame {frame} comes after frame {} (frames must not decrease)",
                    last.frame
                )));
            }
        }
        let action = action(&words[1..]).map_err(err)?;
        events.push(Event { frame, action });
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_action_parses() {
        let text = "\
# a comment line
0 orbit 15 -10
0 pan 0.1 -0.05   # trailing comment
1 zoom 1.5
2 reset
2 renderer raytrace
3 renderer next
3 projection isometric
3 projection scene
3 projection next
3 shading gouraud
3 shading scene
4 shading next
4 channel id
5 channel next
5 frame next
5 frame prev
6 frame 12
6 play on
6 play toggle
7 resize 200 100
8 screenshot out/shot.exr
9 wait-stdin
10 exit
";
        let events = parse_script(text).unwrap();
        let actions: Vec<Action> = events.iter().map(|e| e.action.clone()).collect();
        assert_eq!(
            actions,
            [
                Action::Orbit(15.0, -10.0),
                Action::Pan(0.1, -0.05),
                Action::Zoom(1.5),
                Action::Reset,
                Action::Renderer(Pick::Set(Renderer::Raytrace)),
                Action::Renderer(Pick::Next),
                Action::Projection(Pick::Set(Some(ProjectionKind::Isometric))),
                Action::Projection(Pick::Set(None)),
                Action::Projection(Pick::Next),
                Action::Shading(Pick::Set(Some(ShadingMode::Gouraud))),
                Action::Shading(Pick::Set(None)),
                Action::Shading(Pick::Next),
                Action::Channel(Pick::Set(Channel::Id)),
                Action::Channel(Pick::Next),
                Action::Frame(FrameStep::Next),
                Action::Frame(FrameStep::Prev),
                Action::Frame(FrameStep::At(12)),
                Action::Play(Some(true)),
                Action::Play(None),
                Action::Resize(200, 100),
                Action::Screenshot("out/shot.exr".into()),
                Action::WaitStdin,
                Action::Exit,
            ]
        );
        assert_eq!(events[0].frame, 0);
        assert_eq!(events[2].frame, 1);
        assert_eq!(events.last().unwrap().frame, 10);
    }

    #[test]
    fn bad_lines_are_named() {
        for (text, line, fragment) in [
            ("0 fly", 1, "unknown action 'fly'"),
            ("\n\nx exit", 3, "'x' is not a frame number"),
            ("3 exit\n2 exit", 2, "must not decrease"),
            ("0 zoom 0", 1, "not > 0"),
            ("0 zoom nan", 1, "not a finite number"),
            ("0 orbit 1", 1, "missing argument"),
            ("0 exit now", 1, "takes 0 argument"),
            ("0 resize 0 10", 1, "not a positive integer"),
            ("0 channel alpha", 1, "'alpha' is not colour"),
            ("0 projection fisheye", 1, "'fisheye' is not perspective"),
            ("0 screenshot a.png", 1, "not an .exr path"),
            ("0 frame -1", 1, "not next, prev"),
            ("0", 1, "missing action"),
        ] {
            let e = parse_script(text).unwrap_err();
            assert_eq!(e.line, line, "{text}");
            assert!(e.reason.contains(fragment), "{text}: {}", e.reason);
        }
    }
}
