//! A private Xvfb server for the viewer's tests (installed by tools/setup.sh; a missing Xvfb
//! fails the test) and its screen dump: with `-fbdir` the screen memory is an XWD file, read
//! and decoded here (so no `xwd` is needed).

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

/// A private Xvfb server on a display number it picks itself (`-displayfd`), its screen
/// memory-mapped to an XWD file in `fbdir` (`-fbdir`), killed on drop.
pub struct Xvfb {
    child: Child,
    /// The display name, `:N`.
    pub display: String,
    fbdir: PathBuf,
}

impl Xvfb {
    /// Starts a server whose screen dump goes to `fbdir`.
    pub fn start(fbdir: PathBuf) -> Self {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "320x240x24",
                "-nolisten",
                "tcp",
            ])
            .arg("-fbdir")
            .arg(&fbdir)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("Xvfb is needed for the viewer tests (tools/setup.sh): {e}")
            });
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let number: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb did not report a display number: '{line}'"));
        Self {
            child,
            display: format!(":{number}"),
            fbdir,
        }
    }

    /// The screen as it is now.
    pub fn screen(&self) -> Shot {
        let dump = self.fbdir.join("Xvfb_screen0");
        decode_xwd(&std::fs::read(&dump).unwrap_or_else(|e| panic!("{}: {e}", dump.display())))
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A screenshot of the X screen: width, height and RGB bytes, row 0 at the top.
pub struct Shot {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The pixels, row-major.
    pub rgb: Vec<[u8; 3]>,
}

/// An XWD image decoded (a big-endian header of 25 words, the window name, the colour map,
/// then ZPixmap rows of `bytes_per_line`; 32-bit TrueColor pixels with channel masks).
fn decode_xwd(b: &[u8]) -> Shot {
    let word = |i: usize| u32::from_be_bytes(b[4 * i..4 * i + 4].try_into().unwrap()) as usize;
    let (header, format, width, height) = (word(0), word(2), word(4), word(5));
    let (byte_order, bits, line) = (word(7), word(11), word(12));
    let (red, green, blue, colours) = (word(14) as u32, word(15) as u32, word(16) as u32, word(19));
    assert_eq!((format, bits), (2, 32), "a 32-bit ZPixmap");
    let pixels = header + 12 * colours;
    let channel = |p: u32, mask: u32| ((p & mask) >> mask.trailing_zeros()) as u8;
    let mut rgb = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let at = pixels + y * line + 4 * x;
            let q: [u8; 4] = b[at..at + 4].try_into().unwrap();
            let p = if byte_order == 0 {
                u32::from_le_bytes(q)
            } else {
                u32::from_be_bytes(q)
            };
            rgb.push([channel(p, red), channel(p, green), channel(p, blue)]);
        }
    }
    Shot { width, height, rgb }
}
