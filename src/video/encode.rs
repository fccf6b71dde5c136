//! Frames into a video file, with well-kept encoders only: MP4 (H.264) through Debian's
//! `ffmpeg` as a subprocess (raw RGB on its stdin), GIF through the `gif` crate (each
//! frame quantised to 256 colours by its NeuQuant). The file is written beside its final
//! name and renamed into place when the last frame is in, so an interrupted or failed
//! encoding never leaves a file that looks complete.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use super::VideoError;
use crate::render::Frame;

/// The container a file name asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VideoFormat {
    Mp4,
    Gif,
}

impl VideoFormat {
    /// From the output's extension: `.mp4` or `.gif`.
    pub(crate) fn of(path: &Path) -> Result<VideoFormat, VideoError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("mp4") => Ok(VideoFormat::Mp4),
            Some("gif") => Ok(VideoFormat::Gif),
            _ => Err(VideoError::Format { path: path.to_path_buf() }),
        }
    }
}

/// GIF frame delays are whole hundredths of a second: the nearest to 1 / fps, at least 2
/// (browsers slow a delay of 0 or 1 to 10).
pub(crate) fn gif_delay_cs(fps: f64) -> u16 {
    (100.0 / fps).round().clamp(2.0, 65535.0) as u16
}

enum Sink {
    Ffmpeg {
        child: Child,
        stdin: Option<ChildStdin>,
    },
    /// Taken by `finish`.
    Gif(Option<Box<gif::Encoder<BufWriter<File>>>>),
}

/// An open video file that frames of one size are appended to.
pub(crate) struct VideoWriter {
    sink: Sink,
    /// Where the frames go until `finish` renames the file to `path`.
    partial: PathBuf,
    path: PathBuf,
    width: u32,
    height: u32,
    delay_cs: u16,
    frames: usize,
}

fn partial_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    // The extension stays last: ffmpeg picks its muxer by it.
    path.with_file_name(format!(".{name}.partial.{ext}"))
}

impl VideoWriter {
    /// Opens `path` (its extension picks the format) for `width` x `height` frames at
    /// `fps`.
    pub(crate) fn create(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<Self, VideoError> {
        let format = VideoFormat::of(path)?;
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(VideoError::Fps { fps });
        }
        let partial = partial_path(path);
        let io = |e: io::Error| VideoError::Write { path: path.to_path_buf(), cause: e };
        let sink = match format {
            VideoFormat::Mp4 => {
                let mut child = Command::new("ffmpeg")
                    .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
                    .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
                    .args(["-s", &format!("{width}x{height}"), "-r", &format!("{fps}")])
                    .args(["-i", "pipe:0"])
                    // yuv420p (what players expect) needs even sides: pad by one pixel.
                    .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
                    .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart"])
                    .arg(&partial)
                    .stdin(Stdio::piped())
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .map_err(|e| match e.kind() {
                        io::ErrorKind::NotFound => VideoError::NoFfmpeg,
                        _ => io(e),
                    })?;
                let stdin = child.stdin.take();
                Sink::Ffmpeg { child, stdin }
            }
            VideoFormat::Gif => {
                let file = File::create(&partial).map_err(io)?;
                let (w, h) = (gif_side(width, path)?, gif_side(height, path)?);
                let mut encoder = gif::Encoder::new(BufWriter::new(file), w, h, &[])
                    .map_err(|e| gif_error(path, e))?;
                encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| gif_error(path, e))?;
                Sink::Gif(Some(Box::new(encoder)))
            }
        };
        Ok(VideoWriter {
            sink,
            partial,
            path: path.to_path_buf(),
            width,
            height,
            delay_cs: gif_delay_cs(fps),
            frames: 0,
        })
    }

    /// Appends one frame (of the size the writer was opened with).
    pub(crate) fn push(&mut self, frame: &Frame) -> Result<(), VideoError> {
        if (frame.width, frame.height) != (self.width, self.height) {
            return Err(VideoError::FrameSize {
                expected: (self.width, self.height),
                got: (frame.width, frame.height),
            });
        }
        let path = self.path.clone();
        match &mut self.sink {
            Sink::Ffmpeg { stdin, .. } => {
                let pipe = stdin.as_mut().expect("open until finish");
                if let Err(e) = pipe.write_all(&frame.rgb) {
                    // ffmpeg quit: its own message says why.
                    return Err(self.ffmpeg_failed(Some(e)));
                }
            }
            Sink::Gif(encoder) => {
                let encoder = encoder.as_mut().expect("open until finish");
                let (w, h) = (self.width as u16, self.height as u16);
                let mut f = gif::Frame::from_rgb_speed(w, h, &frame.rgb, 10);
                f.delay = self.delay_cs;
                encoder.write_frame(&f).map_err(|e| gif_error(&path, e))?;
            }
        }
        self.frames += 1;
        Ok(())
    }

    fn ffmpeg_failed(&mut self, cause: Option<io::Error>) -> VideoError {
        let Sink::Ffmpeg { child, stdin } = &mut self.sink else { unreachable!() };
        drop(stdin.take());
        let output = child.stderr.take().map(|mut s| {
            let mut text = String::new();
            let _ = io::Read::read_to_string(&mut s, &mut text);
            text
        });
        let status = child.wait().ok();
        let said = output.unwrap_or_default();
        let said = said.lines().last().unwrap_or("").trim().to_string();
        let _ = std::fs::remove_file(&self.partial);
        VideoError::Ffmpeg {
            path: self.path.clone(),
            message: match (said.is_empty(), cause) {
                (false, _) => said,
                (true, Some(e)) => e.to_string(),
                (true, None) => {
                    format!("exit status {}", status.map(|s| s.to_string()).unwrap_or_default())
                }
            },
        }
    }

    /// Ends the file and moves it to its name; returns the frame count.
    pub(crate) fn finish(mut self) -> Result<usize, VideoError> {
        let path = self.path.clone();
        match &mut self.sink {
            Sink::Ffmpeg { child, stdin } => {
                drop(stdin.take());
                let status =
                    child.wait().map_err(|e| VideoError::Write { path: path.clone(), cause: e })?;
                if !status.success() {
                    return Err(self.ffmpeg_failed(None));
                }
            }
            Sink::Gif(encoder) => {
                let encoder = encoder.take().expect("open until finish");
                let write = |e: io::Error| VideoError::Write { path: path.clone(), cause: e };
                // into_inner writes the trailer.
                let mut file = encoder.into_inner().map_err(write)?;
                file.flush().map_err(write)?;
            }
        }
        std::fs::rename(&self.partial, &self.path)
            .map_err(|e| VideoError::Write { path: self.path.clone(), cause: e })?;
        Ok(self.frames)
    }
}

impl Drop for VideoWriter {
    /// A writer dropped before `finish` (an error, a stop) leaves no file behind.
    fn drop(&mut self) {
        if let Sink::Ffmpeg { child, stdin } = &mut self.sink {
            drop(stdin.take());
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.partial);
    }
}

fn gif_side(side: u32, path: &Path) -> Result<u16, VideoError> {
    u16::try_from(side).map_err(|_| VideoError::Format { path: path.to_path_buf() })
}

fn gif_error(path: &Path, e: gif::EncodingError) -> VideoError {
    VideoError::Write { path: path.to_path_buf(), cause: io::Error::other(e.to_string()) }
}
