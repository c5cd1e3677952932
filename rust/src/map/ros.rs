//! ROS map_server files: a YAML file of metadata naming an image of the occupancy, read and
//! written; images (PGM, PNG) with a resolution given by the caller.
//!
//! Reading follows ROS 1 map_server (`image_loader.cpp` of navigation, noetic) to the value,
//! then turns its `nav_msgs/OccupancyGrid` value into a state:
//!
//! 1. The grey value of a pixel: `color_avg`, the mean of its channels (for `trinary` the
//!    alpha channel is averaged in, as map_server does; for `scale` and `raw` it is not).
//!    With `negate`, `color_avg = 255 - color_avg`.
//! 2. `raw`: the value is `color_avg` itself. Otherwise `p = (255 - color_avg) / 255`: the
//!    value is 100 if `p > occupied_thresh`, 0 if `p < free_thresh`, and in between -1
//!    (`trinary`, or a fully transparent pixel in `scale`) or `99 (p - free) / (occ - free)`
//!    truncated (`scale`).
//! 3. The state: value 0 is `FREE`, 100 is `OBSTACLE`, anything else `UNKNOWN` (-1, and the
//!    graded values of `scale` and `raw`, which map_server itself calls neither free nor
//!    occupied; a three-state map has no room for degrees of belief).
//!
//! Image row 0 is the top of the map; map row 0 is the bottom (`origin` is the lower-left
//! pixel). Images are 8-bit: greyscale, grey with alpha, or colour whose red, green and blue
//! are equal at every pixel (read as grey); any other colour is an error naming the file and
//! the pixel. PGM files are binary (`P5`) or plain (`P2`), with a `maxval` of at most 255
//! (scaled to 0..=255 as SDL_image does, `v * 255 / maxval`). Maps are written in trinary:
//! free 254, occupied 0, unknown 205, with `occupied_thresh: 0.65`, `free_thresh: 0.196`.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::grid::{state, GridSpec, MAX_CELLS};
use crate::scenario::read_regular_file;

use super::OccupancyMap;

/// How map_server reads pixel values (YAML `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Free, occupied or unknown by the two thresholds (the default).
    #[default]
    Trinary,
    /// Like trinary, with graded values between the thresholds and transparency as unknown.
    Scale,
    /// The pixel value is the occupancy value.
    Raw,
}

impl Mode {
    /// The mode from its YAML name.
    pub fn from_name(name: &str) -> Option<Mode> {
        match name {
            "trinary" => Some(Mode::Trinary),
            "scale" => Some(Mode::Scale),
            "raw" => Some(Mode::Raw),
            _ => None,
        }
    }

    /// `"trinary"`, `"scale"` or `"raw"`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Trinary => "trinary",
            Mode::Scale => "scale",
            Mode::Raw => "raw",
        }
    }
}

/// How pixel values become states: the YAML keys other than `image`, `resolution`, `origin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interpretation {
    /// `mode`.
    pub mode: Mode,
    /// `negate`: white is occupied and black free.
    pub negate: bool,
    /// `occupied_thresh`: a pixel whose occupancy probability exceeds it is occupied.
    pub occupied_thresh: f64,
    /// `free_thresh`: a pixel whose occupancy probability is below it is free.
    pub free_thresh: f64,
}

/// Thresholds map_saver writes (and this crate writes): 0.65 and 0.196.
pub const OCCUPIED_THRESH: f64 = 0.65;
/// See [`OCCUPIED_THRESH`].
pub const FREE_THRESH: f64 = 0.196;

/// Pixel values of written maps (those of ROS map_saver).
pub const PIXEL_FREE: u8 = 254;
/// See [`PIXEL_FREE`].
pub const PIXEL_OCCUPIED: u8 = 0;
/// See [`PIXEL_FREE`].
pub const PIXEL_UNKNOWN: u8 = 205;

impl Default for Interpretation {
    /// Trinary, not negated, the thresholds of map_saver (0.65, 0.196).
    fn default() -> Self {
        Interpretation {
            mode: Mode::Trinary,
            negate: false,
            occupied_thresh: OCCUPIED_THRESH,
            free_thresh: FREE_THRESH,
        }
    }
}

impl Interpretation {
    /// Both thresholds in [0, 1], the free one not above the occupied one. `file` names the
    /// YAML file in the error, whose key is the threshold's.
    pub fn validate(&self, file: &str) -> Result<()> {
        for (key, v) in [
            ("occupied_thresh", self.occupied_thresh),
            ("free_thresh", self.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(key, file, format!("must be in [0, 1], got {v}")));
            }
        }
        if self.free_thresh > self.occupied_thresh {
            return Err(bad(
                "free_thresh",
                file,
                format!(
                    "{} is above occupied_thresh {}",
                    self.free_thresh, self.occupied_thresh
                ),
            ));
        }
        Ok(())
    }

    /// The `nav_msgs/OccupancyGrid` value map_server gives a pixel of `channels` 8-bit samples
    /// (grey, grey + alpha, RGB or RGBA): -1, 0..=100, or any 0..=255 in `raw` mode.
    pub fn occupancy_value(&self, pixel: &[u8]) -> i16 {
        let n = pixel.len();
        let has_alpha = n == 2 || n == 4;
        let averaged = if self.mode == Mode::Trinary || !has_alpha {
            n
        } else {
            n - 1
        };
        let sum: u32 = pixel[..averaged].iter().map(|&v| v as u32).sum();
        let mut color_avg = sum as f64 / averaged as f64;
        // map_server's alpha: 1 for one channel, else the last sample (the blue of RGB).
        let alpha = if n == 1 { 1 } else { pixel[n - 1] };
        if self.negate {
            color_avg = 255.0 - color_avg;
        }
        if self.mode == Mode::Raw {
            return color_avg as u8 as i16;
        }
        let occ = (255.0 - color_avg) / 255.0;
        if occ > self.occupied_thresh {
            100
        } else if occ < self.free_thresh {
            0
        } else if self.mode == Mode::Trinary || alpha == 0 {
            -1
        } else {
            let ratio = (occ - self.free_thresh) / (self.occupied_thresh - self.free_thresh);
            if ratio.is_nan() {
                -1 // both thresholds equal to p: map_server divides 0 by 0 here
            } else {
                (99.0 * ratio) as u8 as i16
            }
        }
    }
}

/// The state of an occupancy value: 0 free, 100 obstacle, anything else unknown.
pub fn state_of_value(value: i16) -> u8 {
    match value {
        0 => state::FREE,
        100 => state::OBSTACLE,
        _ => state::UNKNOWN,
    }
}

/// The contents of a map_server YAML file.
#[derive(Clone, Debug, PartialEq)]
pub struct MapYaml {
    /// `image`: the image's path as written (relative to the YAML file's folder, or absolute).
    pub image: String,
    /// `resolution`, metres per pixel.
    pub resolution: f64,
    /// `origin` x and y: the lower-left corner of the lower-left pixel, metres (yaw is 0).
    pub origin: Vec2,
    /// `mode`, `negate`, `occupied_thresh`, `free_thresh`.
    pub interpretation: Interpretation,
}

/// The keys of a map_server YAML file, in the order this crate writes them.
pub const YAML_KEYS: &[&str] = &[
    "image",
    "mode",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
];

/// An 8-bit image, row 0 at the top: `channels` samples per pixel (1 grey, 2 grey + alpha,
/// 3 RGB, 4 RGBA).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Samples per pixel, 1 to 4.
    pub channels: usize,
    /// `height * width * channels` samples, row-major from the top.
    pub data: Vec<u8>,
}

/// The image file formats this crate writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// Binary PGM (`P5`), as ROS map_saver writes.
    Pgm,
    /// 8-bit greyscale PNG.
    Png,
}

impl ImageFormat {
    /// The format of a path by its extension (`.pgm`, `.png`, any case).
    pub fn of_path(path: &Path) -> Option<ImageFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "pgm" => Some(ImageFormat::Pgm),
            "png" => Some(ImageFormat::Png),
            _ => None,
        }
    }

    /// `"pgm"` or `"png"`.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Pgm => "pgm",
            ImageFormat::Png => "png",
        }
    }
}

/// An error in the content of a map file: `key` is the YAML key (or `"image"`), the reason
/// starts with the file.
fn bad(key: &str, file: &str, reason: impl std::fmt::Display) -> Error {
    Error::InvalidScenario {
        key: key.to_string(),
        reason: format!("{file}: {reason}"),
    }
}

/// The most bytes a map_server YAML file may have (as a scenario file).
pub const MAX_MAP_FILE_BYTES: u64 = crate::scenario::MAX_SCENARIO_FILE_BYTES;

/// The most bytes a map image file may have: a 16-bit PGM of [`MAX_CELLS`] pixels, and a
/// header.
pub const MAX_IMAGE_FILE_BYTES: u64 = 2 * MAX_CELLS + (1 << 20);

/// The bytes of an image file: a regular file (a pipe or a device such as `/dev/zero` is
/// refused before it is opened) of at most [`MAX_IMAGE_FILE_BYTES`].
fn read_image(path: &Path) -> std::result::Result<Vec<u8>, String> {
    read_regular_file(path, MAX_IMAGE_FILE_BYTES, "a map image")
}

fn io_error(path: &Path, what: &str, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        reason: format!("{what}: {e}"),
    }
}

// ------------------------------------------------------------------------------------------
// YAML
// ------------------------------------------------------------------------------------------

/// Parses the text of a map_server YAML file (`file` names it in errors).
///
/// The subset of YAML map_server files use, strictly: one `key: value` per line at the start
/// of the line, `#` comments, blank lines, an optional `---` first line; values plain or
/// quoted scalars, `origin` a one-line flow sequence `[x, y, yaw]`. Keys are those of
/// [`YAML_KEYS`]; `image`, `resolution` and `origin` are required (map_server requires
/// `negate` and the thresholds too; here they default to 0, 0.65 and 0.196). `negate` is 0,
/// 1, `true` or `false`; `yaw` must be 0 (a rotated map is not a grid of this crate). An
/// unknown, repeated or missing key, or a value of the wrong kind, is an
/// [`Error::InvalidScenario`] naming the key and the file.
pub fn parse_yaml(text: &str, file: &str) -> Result<MapYaml> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut seen: Vec<(&'static str, Value)> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        let content = strip_comment(line);
        if content.trim().is_empty() || (seen.is_empty() && content.trim_end() == "---") {
            continue;
        }
        if content.starts_with([' ', '\t']) {
            return Err(bad(
                &format!("line {n}"),
                file,
                format!("line {n} is indented; a map_server file has one `key: value` per line"),
            ));
        }
        let Some((key, value)) = content.split_once(':') else {
            return Err(bad(
                &format!("line {n}"),
                file,
                format!("line {n} is not `key: value`: {:?}", line.trim()),
            ));
        };
        let key = key.trim_end();
        let Some(&known) = YAML_KEYS.iter().find(|&&k| k == key) else {
            return Err(bad(
                key,
                file,
                format!(
                    "`{key}` is not a key of a map_server file; the keys are {}",
                    YAML_KEYS.join(", ")
                ),
            ));
        };
        if seen.iter().any(|(k, _)| *k == known) {
            return Err(bad(known, file, format!("`{known}` is given twice")));
        }
        let value = parse_value(value, known, file)?;
        seen.push((known, value));
    }
    let take = |key: &str| seen.iter().find(|(k, _)| *k == key).map(|(_, v)| v);
    let missing = |key: &str| bad(key, file, format!("the required key `{key}` is missing"));
    let image = match take("image").ok_or_else(|| missing("image"))? {
        Value::Scalar(s, _) if !s.is_empty() => s.clone(),
        _ => return Err(bad("image", file, "must be the path of the image file")),
    };
    let resolution = number(
        take("resolution").ok_or_else(|| missing("resolution"))?,
        "resolution",
        file,
    )?;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(bad(
            "resolution",
            file,
            format!("must be a positive number of metres per pixel, got {resolution}"),
        ));
    }
    let origin = match take("origin").ok_or_else(|| missing("origin"))? {
        Value::List(items) if items.len() == 3 => {
            let mut v = [0.0; 3];
            for (slot, item) in v.iter_mut().zip(items) {
                *slot = item
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        bad("origin", file, format!("{item:?} is not a finite number"))
                    })?;
            }
            if v[2] != 0.0 {
                return Err(bad(
                    "origin",
                    file,
                    format!("yaw is {}; only unrotated maps (yaw 0) are supported", v[2]),
                ));
            }
            Vec2::new(v[0], v[1])
        }
        _ => {
            return Err(bad(
                "origin",
                file,
                "must be a list [x, y, yaw] of three numbers",
            ))
        }
    };
    let mut interpretation = Interpretation::default();
    if let Some(v) = take("mode") {
        let name = match v {
            Value::Scalar(s, _) => s.as_str(),
            Value::List(_) => "",
        };
        interpretation.mode = Mode::from_name(name).ok_or_else(|| {
            bad(
                "mode",
                file,
                format!("must be trinary, scale or raw, got {name:?}"),
            )
        })?;
    }
    if let Some(v) = take("negate") {
        interpretation.negate = match v {
            Value::Scalar(s, false) => match s.to_ascii_lowercase().as_str() {
                "0" | "false" => false,
                "1" | "true" => true,
                _ => return Err(bad("negate", file, format!("must be 0 or 1, got {s:?}"))),
            },
            _ => return Err(bad("negate", file, "must be 0 or 1")),
        };
    }
    if let Some(v) = take("occupied_thresh") {
        interpretation.occupied_thresh = number(v, "occupied_thresh", file)?;
    }
    if let Some(v) = take("free_thresh") {
        interpretation.free_thresh = number(v, "free_thresh", file)?;
    }
    interpretation.validate(file)?;
    Ok(MapYaml {
        image,
        resolution,
        origin,
        interpretation,
    })
}

/// A YAML value of the subset: a scalar (its text, and whether it was quoted) or a flow list.
#[derive(Clone, Debug)]
enum Value {
    Scalar(String, bool),
    List(Vec<String>),
}

/// The line up to a `#` that starts a comment (at the start, or after a blank, outside quotes).
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut prev_blank = true;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '#' && prev_blank => return &line[..i],
            None if c == '"' || c == '\'' => quote = Some(c),
            None => {}
        }
        prev_blank = c == ' ' || c == '\t';
    }
    line
}

fn parse_value(raw: &str, key: &str, file: &str) -> Result<Value> {
    let v = raw.trim();
    if v.is_empty() {
        return Err(bad(key, file, format!("`{key}` has no value")));
    }
    if let Some(inner) = v.strip_prefix('[') {
        let Some(inner) = inner.strip_suffix(']') else {
            return Err(bad(
                key,
                file,
                format!("`{key}`: a list must close with `]` on the same line"),
            ));
        };
        let items: Vec<String> = inner.split(',').map(|s| s.trim().to_string()).collect();
        if items
            .iter()
            .any(|s| s.is_empty() || s.contains(['[', ']', '{', '}']))
        {
            return Err(bad(
                key,
                file,
                format!("`{key}`: {v} is not a list of numbers"),
            ));
        }
        return Ok(Value::List(items));
    }
    if let Some(q @ ('"' | '\'')) = v.chars().next() {
        return unquote(v, q)
            .map(|s| Value::Scalar(s, true))
            .ok_or_else(|| bad(key, file, format!("`{key}`: badly quoted value {v}")));
    }
    if v.starts_with(['{', '&', '*', '!', '|', '>', '%', '@', '`']) {
        return Err(bad(
            key,
            file,
            format!("`{key}`: {v} is YAML beyond what a map_server file holds"),
        ));
    }
    Ok(Value::Scalar(v.to_string(), false))
}

/// The text of a quoted scalar `v` (quote `q`): `''` in single quotes, `\\` `\"` in double.
fn unquote(v: &str, q: char) -> Option<String> {
    let body = v.strip_prefix(q)?;
    let mut out = String::new();
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == q {
            if q == '\'' && chars.clone().next() == Some('\'') {
                chars.next();
                out.push('\'');
                continue;
            }
            return chars.as_str().trim().is_empty().then_some(out);
        }
        if q == '"' && c == '\\' {
            match chars.next()? {
                '\\' => out.push('\\'),
                '"' => out.push('"'),
                _ => return None,
            }
            continue;
        }
        out.push(c);
    }
    None
}

fn number(v: &Value, key: &str, file: &str) -> Result<f64> {
    match v {
        Value::Scalar(s, false) => s
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(key, file, format!("must be a finite number, got {s:?}"))),
        _ => Err(bad(key, file, "must be a number")),
    }
}

/// The text of a map_server YAML file for `map` whose image is `image` (a file name).
pub fn yaml_text(map: &OccupancyMap, image: &str) -> String {
    let s = map.spec();
    let plain = !image.is_empty()
        && image
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '/'));
    let image = if plain {
        image.to_string()
    } else {
        format!("\"{}\"", image.replace('\\', "\\\\").replace('"', "\\\""))
    };
    format!(
        "image: {image}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0]\nnegate: 0\n\
         occupied_thresh: {OCCUPIED_THRESH}\nfree_thresh: {FREE_THRESH}\n",
        s.resolution, s.origin.x, s.origin.y
    )
}

// ------------------------------------------------------------------------------------------
// Images
// ------------------------------------------------------------------------------------------

/// Decodes a PGM (`P5` or `P2`) or PNG image from its bytes (`file` names it in errors);
/// the format is told by the first bytes, not the name.
pub fn decode_image(bytes: &[u8], file: &str) -> Result<Image> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(bytes, file)
    } else if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        decode_pgm(bytes, file)
    } else if bytes.starts_with(b"P3") || bytes.starts_with(b"P6") {
        Err(bad(
            "image",
            file,
            "is a colour PPM image; a map image is 8-bit greyscale (PGM or PNG)",
        ))
    } else {
        Err(bad("image", file, "is not a PGM (P5 or P2) or PNG image"))
    }
}

fn check_size(width: u64, height: u64, file: &str) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(bad(
            "image",
            file,
            format!("has no pixels ({width} x {height})"),
        ));
    }
    if width.saturating_mul(height) > MAX_CELLS {
        return Err(bad(
            "image",
            file,
            format!("has {width} x {height} pixels, more than the limit of {MAX_CELLS} cells"),
        ));
    }
    Ok(())
}

/// The header tokens and samples of a PGM file.
struct PgmReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl PgmReader<'_> {
    /// Skips whitespace and `#` comments.
    fn skip_blank(&mut self) {
        while let Some(&b) = self.bytes.get(self.at) {
            if b == b'#' {
                while self
                    .bytes
                    .get(self.at)
                    .is_some_and(|&b| b != b'\n' && b != b'\r')
                {
                    self.at += 1;
                }
            } else if b.is_ascii_whitespace() {
                self.at += 1;
            } else {
                break;
            }
        }
    }

    /// The next decimal number (at most 9 digits), or `None`.
    fn number(&mut self) -> Option<u64> {
        self.skip_blank();
        let start = self.at;
        while self.bytes.get(self.at).is_some_and(|b| b.is_ascii_digit()) {
            self.at += 1;
        }
        let digits = &self.bytes[start..self.at];
        if digits.is_empty() || digits.len() > 9 {
            return None;
        }
        std::str::from_utf8(digits).ok()?.parse().ok()
    }
}

fn decode_pgm(bytes: &[u8], file: &str) -> Result<Image> {
    let ascii = bytes.starts_with(b"P2");
    let mut r = PgmReader { bytes, at: 2 };
    let header = |what: &str| bad("image", file, format!("PGM header: bad or missing {what}"));
    let width = r.number().ok_or_else(|| header("width"))?;
    let height = r.number().ok_or_else(|| header("height"))?;
    let maxval = r.number().ok_or_else(|| header("maxval"))?;
    check_size(width, height, file)?;
    if maxval == 0 || maxval > 255 {
        return Err(bad(
            "image",
            file,
            format!("PGM maxval is {maxval}; a map image is 8-bit (maxval 1 to 255)"),
        ));
    }
    let count = (width * height) as usize;
    let samples: Vec<u64> = if ascii {
        // No more numbers than bytes: a header's claim allocates nothing the file lacks.
        let mut v = Vec::with_capacity(count.min(bytes.len()));
        for _ in 0..count {
            v.push(r.number().ok_or_else(|| {
                bad("image", file, format!("PGM data: expected {count} numbers"))
            })?);
        }
        v
    } else {
        // Exactly one whitespace byte separates maxval from the samples.
        if !bytes.get(r.at).is_some_and(|b| b.is_ascii_whitespace()) {
            return Err(header("whitespace after maxval"));
        }
        let start = r.at + 1;
        let raw = bytes.get(start..start + count).ok_or_else(|| {
            bad(
                "image",
                file,
                format!(
                    "PGM data is truncated: {count} pixels expected, {} bytes found",
                    bytes.len().saturating_sub(start)
                ),
            )
        })?;
        raw.iter().map(|&b| b as u64).collect()
    };
    if let Some(k) = samples.iter().position(|&v| v > maxval) {
        return Err(bad(
            "image",
            file,
            format!(
                "PGM pixel (column {}, row {} from the top) is {}, above maxval {maxval}",
                k % width as usize,
                k / width as usize,
                samples[k]
            ),
        ));
    }
    let data = samples
        .into_iter()
        .map(|v| (v * 255 / maxval) as u8)
        .collect();
    Ok(Image {
        width: width as usize,
        height: height as usize,
        channels: 1,
        data,
    })
}

/// The most bytes a decoded PNG may take (a 32768 x 32768 grey map).
const PNG_LIMIT: usize = 1 << 30;

fn decode_png(bytes: &[u8], file: &str) -> Result<Image> {
    let png_error = |e: png::DecodingError| bad("image", file, format!("bad PNG: {e}"));
    let mut decoder =
        png::Decoder::new_with_limits(std::io::Cursor::new(bytes), png::Limits { bytes: 1 << 32 });
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(png_error)?;
    let (width, height) = {
        let info = reader.info();
        (info.width as u64, info.height as u64)
    };
    check_size(width, height, file)?;
    let (colour, depth) = reader.output_color_type();
    if depth != png::BitDepth::Eight {
        return Err(bad(
            "image",
            file,
            format!("is a {}-bit PNG; a map image is 8-bit", depth as u8),
        ));
    }
    let channels = match colour {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => {
            return Err(bad(
                "image",
                file,
                "is an indexed PNG that could not be expanded",
            ))
        }
    };
    let size = reader
        .output_buffer_size()
        .filter(|&n| n <= PNG_LIMIT)
        .ok_or_else(|| bad("image", file, "is too large to decode (more than 1 GiB)"))?;
    let mut buf = vec![0u8; size];
    let out = reader.next_frame(&mut buf).map_err(png_error)?;
    let row = width as usize * channels;
    let mut data = Vec::with_capacity(row * height as usize);
    for y in 0..height as usize {
        let line = buf
            .get(y * out.line_size..y * out.line_size + row)
            .ok_or_else(|| bad("image", file, "PNG rows are shorter than its width"))?;
        data.extend_from_slice(line);
    }
    Ok(Image {
        width: width as usize,
        height: height as usize,
        channels,
        data,
    })
}

impl Image {
    /// The states of the map, row 0 the bottom (the image's last row), by `interpretation`.
    /// A colour pixel whose red, green and blue differ is an error naming `file`.
    pub fn states(&self, interpretation: &Interpretation, file: &str) -> Result<Vec<u8>> {
        let (w, h, n) = (self.width, self.height, self.channels);
        if !(1..=4).contains(&n) || self.data.len() != w * h * n {
            return Err(bad(
                "image",
                file,
                "pixel data do not match the image's size",
            ));
        }
        let mut states = vec![state::UNKNOWN; w * h];
        // Four-byte pixel values cover 256^4 cases; a lookup of the single-grey case is
        // what every real map is, so compute the table once for 1 channel.
        let table: Option<Vec<u8>> = (n == 1).then(|| {
            (0..=255u8)
                .map(|v| state_of_value(interpretation.occupancy_value(&[v])))
                .collect()
        });
        for (y, row) in self.data.chunks_exact(w * n).enumerate() {
            let out = &mut states[(h - 1 - y) * w..(h - y) * w];
            for (x, (px, s)) in row.chunks_exact(n).zip(out.iter_mut()).enumerate() {
                if n >= 3 && !(px[0] == px[1] && px[1] == px[2]) {
                    return Err(bad(
                        "image",
                        file,
                        format!(
                            "is not greyscale: pixel (column {x}, row {y} from the top) is \
                             ({}, {}, {}); a map image is 8-bit grey (colour is read only when \
                             red, green and blue are equal at every pixel)",
                            px[0], px[1], px[2]
                        ),
                    ));
                }
                *s = match &table {
                    Some(t) => t[px[0] as usize],
                    None => state_of_value(interpretation.occupancy_value(px)),
                };
            }
        }
        Ok(states)
    }
}

// ------------------------------------------------------------------------------------------
// Maps in and out
// ------------------------------------------------------------------------------------------

impl OccupancyMap {
    /// The map of image bytes (PGM or PNG, see [`decode_image`]) with cells of `resolution`
    /// metres, the lower-left corner of the lower-left pixel at `origin`.
    pub fn from_image_bytes(
        bytes: &[u8],
        file: &str,
        resolution: f64,
        origin: Vec2,
        interpretation: &Interpretation,
    ) -> Result<Self> {
        interpretation.validate(file)?;
        let image = decode_image(bytes, file)?;
        let spec = GridSpec::new(origin, resolution, image.width, image.height)?;
        let states = image.states(interpretation, file)?;
        OccupancyMap::from_states(spec, states)
    }

    /// The map of an image file (PGM or PNG).
    pub fn from_image_file(
        path: &Path,
        resolution: f64,
        origin: Vec2,
        interpretation: &Interpretation,
    ) -> Result<Self> {
        let bytes = read_image(path).map_err(|e| io_error(path, "cannot read the image", e))?;
        OccupancyMap::from_image_bytes(
            &bytes,
            &path.display().to_string(),
            resolution,
            origin,
            interpretation,
        )
    }

    /// The map of a map_server YAML text (`file` names it in errors), whose image `read`
    /// gives the bytes of (it is called with the YAML's `image` value).
    pub fn from_ros_yaml_str(
        text: &str,
        file: &str,
        read: impl FnOnce(&str) -> Result<(Vec<u8>, String)>,
    ) -> Result<Self> {
        let meta = parse_yaml(text, file)?;
        let (bytes, image_file) = read(&meta.image)?;
        OccupancyMap::from_image_bytes(
            &bytes,
            &image_file,
            meta.resolution,
            meta.origin,
            &meta.interpretation,
        )
    }

    /// The map of a map_server YAML file; its image is read relative to the YAML file's
    /// folder unless its path is absolute. A missing image is an [`Error::Io`] naming the
    /// image's path.
    pub fn from_ros_file(path: &Path) -> Result<Self> {
        let bytes = read_regular_file(path, MAX_MAP_FILE_BYTES, "a map file")
            .map_err(|e| io_error(path, "cannot read the map file", e))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| io_error(path, "cannot read the map file", format!("not UTF-8 ({e})")))?;
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        OccupancyMap::from_ros_yaml_str(&text, &path.display().to_string(), |image| {
            let image_path: PathBuf = folder.join(image);
            let bytes = read_image(&image_path).map_err(|e| {
                io_error(
                    &image_path,
                    &format!("cannot read the image named by {}", path.display()),
                    e,
                )
            })?;
            Ok((bytes, image_path.display().to_string()))
        })
    }

    /// The map as an image of the pixels map_saver writes (free 254, obstacle 0, unknown
    /// 205), row 0 the top.
    fn trinary_pixels(&self) -> Vec<u8> {
        let s = self.spec();
        let mut out = Vec::with_capacity(s.len());
        for row in self.states().chunks_exact(s.nx).rev() {
            out.extend(row.iter().map(|&v| match v {
                state::FREE => PIXEL_FREE,
                state::OBSTACLE => PIXEL_OCCUPIED,
                _ => PIXEL_UNKNOWN,
            }));
        }
        out
    }

    /// The map as a binary PGM (`P5`) image.
    pub fn to_pgm(&self) -> Vec<u8> {
        let s = self.spec();
        let mut out = format!(
            "P5\n# CREATOR: discoverage {} {} m/pix\n{} {}\n255\n",
            env!("CARGO_PKG_VERSION"),
            s.resolution,
            s.nx,
            s.ny
        )
        .into_bytes();
        out.extend(self.trinary_pixels());
        out
    }

    /// The map as an 8-bit greyscale PNG image.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let s = self.spec();
        let fail = |e: png::EncodingError| Error::Io {
            path: "<png>".into(),
            reason: format!("cannot encode the map as PNG: {e}"),
        };
        let (w, h) = (u32::try_from(s.nx), u32::try_from(s.ny));
        let (Ok(w), Ok(h)) = (w, h) else {
            return Err(Error::param("map", "is too large for a PNG image"));
        };
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, w, h);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(fail)?;
            writer
                .write_image_data(&self.trinary_pixels())
                .map_err(fail)?;
            writer.finish().map_err(fail)?;
        }
        Ok(out)
    }

    /// The image in `format`.
    pub fn to_image(&self, format: ImageFormat) -> Result<Vec<u8>> {
        match format {
            ImageFormat::Pgm => Ok(self.to_pgm()),
            ImageFormat::Png => self.to_png(),
        }
    }

    /// The files of a map_server map whose YAML file is named `yaml_name`: `(name, bytes)` of
    /// the YAML file and of its image (the same stem, extension of `format`), in that order.
    pub fn ros_files(
        &self,
        yaml_name: &str,
        format: ImageFormat,
    ) -> Result<Vec<(String, Vec<u8>)>> {
        let stem = Path::new(yaml_name)
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| !s.is_empty())
            .ok_or_else(|| {
                Error::param("path", format!("{yaml_name:?} has no file name to write"))
            })?;
        let image = format!("{stem}.{}", format.extension());
        let yaml = yaml_text(self, &image);
        Ok(vec![
            (format!("{stem}.yaml"), yaml.into_bytes()),
            (image, self.to_image(format)?),
        ])
    }

    /// Writes the map to `path`: a `.yaml`/`.yml` path gets the YAML file and its image beside
    /// it (`image_format`, PGM by default); a `.pgm` or `.png` path the image alone. Each file
    /// is written to a temporary file first and renamed into place.
    pub fn write_file(&self, path: &Path, image_format: Option<ImageFormat>) -> Result<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let folder = path.parent().unwrap_or(Path::new(""));
        let files = match ext.as_deref() {
            Some("yaml" | "yml") => {
                let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                let mut files = self.ros_files(name, image_format.unwrap_or(ImageFormat::Pgm))?;
                files[0].0 = name.to_string(); // keep `.yml` if that was asked for
                files
            }
            _ => {
                let format = ImageFormat::of_path(path).ok_or_else(|| {
                    Error::param(
                        "path",
                        format!(
                            "{}: a map is written as .yaml (with its image), .pgm or .png",
                            path.display()
                        ),
                    )
                })?;
                if image_format.is_some_and(|f| f != format) {
                    return Err(Error::param(
                        "image_format",
                        format!("does not match the extension of {}", path.display()),
                    ));
                }
                let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                vec![(name.to_string(), self.to_image(format)?)]
            }
        };
        for (name, bytes) in files {
            write_atomic(&folder.join(name), &bytes)?;
        }
        Ok(())
    }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it to `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("map");
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let done = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = done {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_error(path, "cannot write the map", e));
    }
    Ok(())
}
