//! ROS `map_server` maps: a YAML file naming an image (PGM or PNG) with resolution and origin.
//! Occupancy follows map_server's trinary mode: `p = (255 − pixel) / 255` (or `pixel / 255`
//! with `negate: 1`); `p > occupied_thresh` is occupied, `p < free_thresh` free, anything in
//! between is unknown and counts as an obstacle — the simulated chair may not drive where the
//! floor plan does not say it can.

use crate::OccupancyMap;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum MapError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Yaml { path: String, message: String },
    #[error("{path}: field `{field}`: {message}")]
    Field {
        path: String,
        field: String,
        message: String,
    },
    #[error("{path}: image: {message}")]
    Image { path: String, message: String },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default)]
    negate: i64,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default)]
    mode: Option<String>,
}

/// A decoded grey-scale image, row 0 at the top.
struct Grey {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

pub fn load_ros_map(yaml_path: &Path) -> Result<OccupancyMap, MapError> {
    let ypath = yaml_path.display().to_string();
    let text = std::fs::read_to_string(yaml_path).map_err(|source| MapError::Read {
        path: ypath.clone(),
        source,
    })?;
    let y: MapYaml = serde_yaml::from_str(&text).map_err(|e| MapError::Yaml {
        path: ypath.clone(),
        message: e.to_string(),
    })?;
    let field = |field: &str, message: &str| MapError::Field {
        path: ypath.clone(),
        field: field.to_string(),
        message: message.to_string(),
    };
    if !(y.resolution.is_finite() && y.resolution > 0.0 && y.resolution <= 1.0) {
        return Err(field("resolution", "must be in (0, 1] m per pixel"));
    }
    if y.origin.len() != 3 || y.origin.iter().any(|v| !v.is_finite()) {
        return Err(field("origin", "must be [x, y, yaw] with finite numbers"));
    }
    if y.origin[2].abs() > 1e-9 {
        return Err(field("origin", "a rotated map (yaw ≠ 0) is not supported"));
    }
    if y.negate != 0 && y.negate != 1 {
        return Err(field("negate", "must be 0 or 1"));
    }
    if !(0.0..=1.0).contains(&y.occupied_thresh)
        || !(0.0..=1.0).contains(&y.free_thresh)
        || y.free_thresh > y.occupied_thresh
    {
        return Err(field(
            "occupied_thresh",
            "need 0 ≤ free_thresh ≤ occupied_thresh ≤ 1",
        ));
    }
    if let Some(mode) = &y.mode {
        if mode != "trinary" {
            return Err(field("mode", "only `trinary` is supported"));
        }
    }
    let image_path: PathBuf = {
        let p = PathBuf::from(&y.image);
        if p.is_absolute() {
            p
        } else {
            yaml_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    let ipath = image_path.display().to_string();
    let bytes = std::fs::read(&image_path).map_err(|source| MapError::Read {
        path: ipath.clone(),
        source,
    })?;
    let img = if bytes.starts_with(b"\x89PNG") {
        decode_png(&bytes)
    } else {
        decode_pgm(&bytes)
    }
    .map_err(|message| MapError::Image {
        path: ipath.clone(),
        message,
    })?;
    if img.width == 0 || img.height == 0 || img.width * img.height > 64_000_000 {
        return Err(MapError::Image {
            path: ipath,
            message: format!("unusable size {}×{}", img.width, img.height),
        });
    }
    let mut map = OccupancyMap::new(
        img.width,
        img.height,
        y.resolution,
        y.origin[0],
        y.origin[1],
    );
    for row in 0..img.height {
        for col in 0..img.width {
            let px = img.pixels[row * img.width + col] as f64;
            let p = if y.negate == 1 {
                px / 255.0
            } else {
                (255.0 - px) / 255.0
            };
            let occupied = p >= y.free_thresh; // occupied or unknown
                                               // Image row 0 is the top of the map (largest y).
            map.set_occupied(col, img.height - 1 - row, occupied);
        }
    }
    Ok(map.finish())
}

fn decode_png(bytes: &[u8]) -> Result<Grey, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = info.color_type.samples();
    let pixels = buf[..w * h * channels]
        .chunks(channels)
        .map(|px| match channels {
            1 | 2 => px[0],
            // map_server averages the colour channels
            _ => ((px[0] as u16 + px[1] as u16 + px[2] as u16) / 3) as u8,
        })
        .collect();
    Ok(Grey {
        width: w,
        height: h,
        pixels,
    })
}

/// Netpbm grey maps: binary `P5` (as map_saver writes) and plain `P2`.
fn decode_pgm(bytes: &[u8]) -> Result<Grey, String> {
    let mut pos = 0usize;
    let mut token = || -> Result<String, String> {
        loop {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if pos < bytes.len() && bytes[pos] == b'#' {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
                continue;
            }
            break;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("unexpected end of header".into());
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    let magic = token()?;
    if magic != "P5" && magic != "P2" {
        return Err(format!("not a PGM or PNG image (magic `{magic}`)"));
    }
    let num = |t: String, what: &str| t.parse::<usize>().map_err(|_| format!("bad {what} `{t}`"));
    let width = num(token()?, "width")?;
    let height = num(token()?, "height")?;
    let maxval = num(token()?, "maxval")?;
    if maxval == 0 || maxval > 65535 {
        return Err(format!("bad maxval {maxval}"));
    }
    let n = width.checked_mul(height).ok_or("image too large")?;
    let scale = |v: usize| ((v.min(maxval) * 255 + maxval / 2) / maxval) as u8;
    let mut pixels = Vec::with_capacity(n);
    if magic == "P5" {
        pos += 1; // the single whitespace after maxval
        let bpp = if maxval < 256 { 1 } else { 2 };
        let data = bytes
            .get(pos..pos + n * bpp)
            .ok_or(format!("pixel data truncated: need {} bytes", n * bpp))?;
        for i in 0..n {
            let v = if bpp == 1 {
                data[i] as usize
            } else {
                (data[2 * i] as usize) << 8 | data[2 * i + 1] as usize
            };
            pixels.push(scale(v));
        }
    } else {
        for _ in 0..n {
            pixels.push(scale(num(token()?, "pixel")?));
        }
    }
    Ok(Grey {
        width,
        height,
        pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, data: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, data).unwrap();
        p
    }

    fn tmpdir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rolland-world-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn loads_a_binary_pgm_with_row_zero_at_the_top() {
        let d = tmpdir("pgm");
        // 3×2 image: top row black (occupied) at column 0, the rest white.
        let mut pgm = b"P5\n# map_saver\n3 2\n255\n".to_vec();
        pgm.extend_from_slice(&[0, 254, 254, 254, 254, 205]);
        write(&d, "m.pgm", &pgm);
        let y = write(&d, "m.yaml", b"image: m.pgm\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        let m = load_ros_map(&y).unwrap();
        assert_eq!((m.width, m.height), (3, 2));
        assert!(m.is_occupied_cell(0, 1), "top-left pixel is the top row");
        assert!(!m.is_occupied_cell(0, 0));
        assert!(
            m.is_occupied_cell(2, 0),
            "205 is unknown, treated as an obstacle"
        );
        assert!(!m.is_occupied(-0.75, 2.25));
    }

    #[test]
    fn loads_a_png() {
        let d = tmpdir("png");
        let mut out = Vec::new();
        {
            let mut e = png::Encoder::new(&mut out, 2, 2);
            e.set_color(png::ColorType::Grayscale);
            e.set_depth(png::BitDepth::Eight);
            let mut w = e.write_header().unwrap();
            w.write_image_data(&[255, 0, 255, 255]).unwrap();
        }
        write(&d, "p.png", &out);
        let y = write(&d, "p.yaml", b"image: p.png\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        let m = load_ros_map(&y).unwrap();
        assert!(m.is_occupied_cell(1, 1));
        assert!(!m.is_occupied_cell(0, 1) && !m.is_occupied_cell(0, 0));
    }

    #[test]
    fn bad_files_name_the_file_and_field() {
        let d = tmpdir("bad");
        let y = write(&d, "a.yaml", b"image: none.pgm\nresolution: -1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        let e = load_ros_map(&y).unwrap_err().to_string();
        assert!(e.contains("a.yaml") && e.contains("resolution"), "{e}");
        let y = write(&d, "b.yaml", b"image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        let e = load_ros_map(&y).unwrap_err().to_string();
        assert!(e.contains("none.pgm"), "{e}");
        write(&d, "t.pgm", b"P5\n4 4\n255\n\x00\x00");
        let y = write(&d, "c.yaml", b"image: t.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
        let e = load_ros_map(&y).unwrap_err().to_string();
        assert!(e.contains("t.pgm") && e.contains("truncated"), "{e}");
        let y = write(&d, "d.yaml", b"image: t.pgm\nresolution: [oops\n");
        let e = load_ros_map(&y).unwrap_err().to_string();
        assert!(e.contains("d.yaml") && e.contains("line"), "{e}");
    }
}
