//! A small z-buffer rasterizer for still (unskinned) scenes, independent of celhull: what a
//! viewer draws at each pixel (background, the model, or its outline), with MASK materials
//! cut by their texture's alpha and single-sided materials culled as glTF says. Tests use it
//! to measure what a user sees: the share of the ring around a silhouette the line covers.

use super::gltf::{Gltf, world_matrices};
use super::role;
use glam::{Vec2, Vec3, Vec4};
use serde_json::Value;

/// What a pixel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Seen {
    /// Nothing: the background.
    Background,
    /// A body (any material that is not an outline), its front face.
    Body,
    /// A body's back face (a double-sided one seen from inside, through a cut).
    Inside,
    /// A celhull outline material.
    Line,
}

/// A camera looking at `target` from `eye` (y up), with a vertical field of view in degrees.
pub struct Camera {
    /// Where it is.
    pub eye: Vec3,
    /// What it looks at.
    pub target: Vec3,
    /// Vertical field of view, degrees.
    pub fov_y: f32,
    /// Width and height in pixels (square pixels).
    pub size: usize,
}

impl Camera {
    /// Pixels per world unit at distance `d` from the eye.
    pub fn pixels_per_unit(&self, d: f32) -> f32 {
        self.size as f32 / (2.0 * d * (self.fov_y.to_radians() / 2.0).tan())
    }
}

/// A decoded texture: RGBA texels and how it wraps.
struct Texture {
    width: usize,
    height: usize,
    rgba: Vec<u8>,
    repeat: [bool; 2],
}

impl Texture {
    /// The alpha nearest to `uv`.
    fn alpha(&self, uv: Vec2) -> f32 {
        let pick = |c: f32, n: usize, wrap: bool| {
            let i = (c * n as f32).floor() as i64;
            if wrap {
                i.rem_euclid(n as i64) as usize
            } else {
                i.clamp(0, n as i64 - 1) as usize
            }
        };
        let x = pick(uv.x, self.width, self.repeat[0]);
        let y = pick(uv.y, self.height, self.repeat[1]);
        f32::from(self.rgba[(y * self.width + x) * 4 + 3]) / 255.0
    }
}

/// How a primitive's material draws.
struct Look {
    seen: Seen,
    double_sided: bool,
    /// For MASK: the texture, its UV set, the factor's alpha and the cutoff.
    mask: Option<(Texture, usize, f32, f32)>,
}

fn look(g: &Gltf, material: Option<u64>) -> Look {
    let m = material.map_or(Value::Null, |m| g.json["materials"][m as usize].clone());
    let seen = if role(&m) == Some("outline") {
        Seen::Line
    } else {
        Seen::Body
    };
    let double_sided = m["doubleSided"].as_bool().unwrap_or(false);
    let mask = (m["alphaMode"].as_str() == Some("MASK")).then(|| {
        let info = &m["pbrMetallicRoughness"]["baseColorTexture"];
        let factor = m["pbrMetallicRoughness"]["baseColorFactor"][3]
            .as_f64()
            .unwrap_or(1.0) as f32;
        let cutoff = m["alphaCutoff"].as_f64().unwrap_or(0.5) as f32;
        let texture = &g.json["textures"][info["index"].as_u64().unwrap() as usize];
        let image = &g.json["images"][texture["source"].as_u64().unwrap() as usize];
        let bytes = match image["bufferView"].as_u64() {
            Some(v) => g.view(v as usize).to_vec(),
            None => super::gltf::uri_bytes(image["uri"].as_str().unwrap(), &g.dir),
        };
        let img = image::load_from_memory(&bytes).unwrap().to_rgba8();
        let sampler = texture["sampler"]
            .as_u64()
            .map_or(Value::Null, |s| g.json["samplers"][s as usize].clone());
        let wrap = |k: &str| sampler[k].as_u64() != Some(33071);
        let tex = Texture {
            width: img.width() as usize,
            height: img.height() as usize,
            rgba: img.into_raw(),
            repeat: [wrap("wrapS"), wrap("wrapT")],
        };
        let set = info["texCoord"].as_u64().unwrap_or(0) as usize;
        (tex, set, factor, cutoff)
    });
    Look {
        seen,
        double_sided,
        mask,
    }
}

/// What each pixel of `camera`'s view of `g` shows, rows top first.
pub fn render(g: &Gltf, camera: &Camera) -> Vec<Seen> {
    let n = camera.size;
    let view = glam::camera::rh::view::look_at_mat4(camera.eye, camera.target, Vec3::Y);
    let proj =
        glam::camera::rh::proj::opengl::perspective(camera.fov_y.to_radians(), 1.0, 0.01, 1000.0);
    let mut depth = vec![f32::INFINITY; n * n];
    let mut seen = vec![Seen::Background; n * n];
    let worlds = world_matrices(&g.json);
    for (node, world) in g.json["nodes"]
        .as_array()
        .into_iter()
        .flatten()
        .zip(&worlds)
    {
        let Some(mesh) = node["mesh"].as_u64() else {
            continue;
        };
        let mirrored = world.determinant() < 0.0;
        let clip = proj * view * *world;
        let prims = g.json["meshes"][mesh as usize]["primitives"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        for (p, prim) in prims.iter().enumerate() {
            let look = look(g, prim["material"].as_u64());
            let pos = g.vec3(prim["attributes"]["POSITION"].as_u64().unwrap() as usize);
            let uvs: Vec<f32> = look.mask.as_ref().map_or(Vec::new(), |m| {
                let a = prim["attributes"][format!("TEXCOORD_{}", m.1)]
                    .as_u64()
                    .unwrap();
                g.floats(a as usize, 2)
            });
            let screen: Vec<Vec4> = pos
                .iter()
                .map(|&p| {
                    let c = clip * Vec3::from_array(p).extend(1.0);
                    // x, y in pixels (y down), z / w for depth, 1 / w for perspective.
                    let inv = 1.0 / c.w;
                    Vec4::new(
                        (c.x * inv + 1.0) * 0.5 * n as f32,
                        (1.0 - c.y * inv) * 0.5 * n as f32,
                        c.z * inv,
                        inv,
                    )
                })
                .collect();
            for t in g.triangles(mesh as usize, p) {
                let [a, b, c] = t.map(|i| screen[i as usize]);
                if [a, b, c].iter().any(|v| v.w <= 0.0) {
                    continue;
                }
                // Counter-clockwise in glTF is front; y is down on screen, so front faces
                // have a negative signed area here (positive when mirrored).
                let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
                if area == 0.0 {
                    continue;
                }
                let front = (area < 0.0) != mirrored;
                if !front && !look.double_sided {
                    continue;
                }
                let uv = |i: u32| {
                    if uvs.is_empty() {
                        Vec2::ZERO
                    } else {
                        Vec2::new(uvs[2 * i as usize], uvs[2 * i as usize + 1])
                    }
                };
                let [ua, ub, uc] = t.map(uv);
                let x0 = a.x.min(b.x).min(c.x).floor().max(0.0) as usize;
                let x1 = (a.x.max(b.x).max(c.x).ceil() as usize).min(n);
                let y0 = a.y.min(b.y).min(c.y).floor().max(0.0) as usize;
                let y1 = (a.y.max(b.y).max(c.y).ceil() as usize).min(n);
                for y in y0..y1 {
                    for x in x0..x1 {
                        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                        let w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
                        let w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
                        let w2 = 1.0 - w0 - w1;
                        if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                            continue;
                        }
                        let z = w0 * a.z + w1 * b.z + w2 * c.z;
                        let i = y * n + x;
                        if z >= depth[i] || z < -1.0 {
                            continue;
                        }
                        if let Some((tex, _, factor, cutoff)) = &look.mask {
                            let q = w0 * a.w + w1 * b.w + w2 * c.w;
                            let at = (ua * (w0 * a.w) + ub * (w1 * b.w) + uc * (w2 * c.w)) / q;
                            if tex.alpha(at) * factor < *cutoff {
                                continue;
                            }
                        }
                        depth[i] = z;
                        seen[i] = match look.seen {
                            Seen::Body if !front => Seen::Inside,
                            s => s,
                        };
                    }
                }
            }
        }
    }
    seen
}

/// The share of the ring around `original`'s silhouette (its background pixels within
/// `reach` pixels of a pixel it draws) that `baked` covers with its line.
pub fn ring_coverage(original: &[Seen], baked: &[Seen], size: usize, reach: f32) -> f32 {
    let reach = reach.max(1.0);
    let r = reach.ceil() as i64;
    let (mut ring, mut covered) = (0usize, 0usize);
    for y in 0..size as i64 {
        for x in 0..size as i64 {
            let i = (y * size as i64 + x) as usize;
            if original[i] != Seen::Background {
                continue;
            }
            let near = (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    (dx * dx + dy * dy) as f32 <= reach * reach
                        && (0..size as i64).contains(&nx)
                        && (0..size as i64).contains(&ny)
                        && original[(ny * size as i64 + nx) as usize] != Seen::Background
                })
            });
            if near {
                ring += 1;
                covered += usize::from(baked[i] == Seen::Line);
            }
        }
    }
    covered as f32 / ring.max(1) as f32
}
