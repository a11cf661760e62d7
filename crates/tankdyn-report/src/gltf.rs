//! glTF 2.0 export of a multibody run: every body of `poses.bin` as a node with its shape
//! (a box or a cylinder, the 3D player's), and one animation of every body's translation and
//! rotation at the recorded frames, in a binary `.glb` (for Blender and any glTF viewer).
//! The JSON is built with `gltf-json` (the gltf-rs project's types); the world's Z-up frame
//! (ISO 8855) becomes glTF's Y-up by a root node turned −90° about X.

use std::collections::HashMap;
use std::path::Path;

use gj::validation::{Checked::Valid, USize64};
use gltf_json as gj;
use tankdyn_sim::poses::{BodyShape, FLOATS_PER_BODY, Poses};
use tankdyn_sim::{Result, SimError};

/// What [`write_glb`] wrote.
#[derive(Debug, Clone)]
pub struct GlbInfo {
    pub bytes: usize,
    pub bodies: usize,
    pub frames: usize,
    pub meshes: usize,
}

/// Triangles of a shape: positions, normals (flat per face), indices.
struct Geometry {
    pos: Vec<[f32; 3]>,
    nrm: Vec<[f32; 3]>,
    idx: Vec<u32>,
}

fn box_geometry(s: [f64; 3]) -> Geometry {
    let h = [0.5 * s[0] as f32, 0.5 * s[1] as f32, 0.5 * s[2] as f32];
    let mut g = Geometry {
        pos: Vec::new(),
        nrm: Vec::new(),
        idx: Vec::new(),
    };
    // per face: the axis of its normal and its sign; two in-plane axes chosen so that the
    // corners run counter-clockwise seen from outside
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = g.pos.len() as u32;
            let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
            for (a, b) in corners {
                let mut p = [0.0f32; 3];
                p[axis] = sign * h[axis];
                p[u] = a * h[u];
                p[v] = sign * b * h[v];
                g.pos.push(p);
                let mut n = [0.0f32; 3];
                n[axis] = sign;
                g.nrm.push(n);
            }
            g.idx
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    g
}

/// A cylinder about the y axis, `n` facets.
fn cylinder_geometry(radius: f64, length: f64, n: usize) -> Geometry {
    let (r, h) = (radius as f32, 0.5 * length as f32);
    let mut g = Geometry {
        pos: Vec::new(),
        nrm: Vec::new(),
        idx: Vec::new(),
    };
    let ang = |k: usize| 2.0 * std::f32::consts::PI * k as f32 / n as f32;
    // the side: two rings with radial normals
    for k in 0..n {
        let (s, c) = ang(k).sin_cos();
        for y in [h, -h] {
            g.pos.push([r * c, y, r * s]);
            g.nrm.push([c, 0.0, s]);
        }
    }
    for k in 0..n {
        let (a, b) = (2 * k as u32, 2 * ((k + 1) % n) as u32);
        // outward winding: (top_k, top_k+1, bottom_k) seen from outside
        g.idx.extend_from_slice(&[a, b, a + 1, b, b + 1, a + 1]);
    }
    // the caps, with their own vertices (flat normals)
    for (y, ny) in [(h, 1.0f32), (-h, -1.0)] {
        let centre = g.pos.len() as u32;
        g.pos.push([0.0, y, 0.0]);
        g.nrm.push([0.0, ny, 0.0]);
        for k in 0..n {
            let (s, c) = ang(k).sin_cos();
            g.pos.push([r * c, y, r * s]);
            g.nrm.push([0.0, ny, 0.0]);
        }
        for k in 0..n as u32 {
            let (a, b) = (centre + 1 + k, centre + 1 + (k + 1) % n as u32);
            if ny > 0.0 {
                g.idx.extend_from_slice(&[centre, b, a]);
            } else {
                g.idx.extend_from_slice(&[centre, a, b]);
            }
        }
    }
    g
}

/// The binary buffer and the accessors into it.
struct Builder {
    root: gj::Root,
    bin: Vec<u8>,
    buffer: gj::Index<gj::Buffer>,
}

impl Builder {
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<gj::buffer::Target>,
    ) -> gj::Index<gj::buffer::View> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(gj::buffer::View {
            buffer: self.buffer,
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    fn accessor(
        &mut self,
        view: gj::Index<gj::buffer::View>,
        count: usize,
        component: gj::accessor::ComponentType,
        type_: gj::accessor::Type,
        min: Option<gj::Value>,
        max: Option<gj::Value>,
    ) -> gj::Index<gj::Accessor> {
        self.root.push(gj::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(gj::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3(
        &mut self,
        v: &[[f32; 3]],
        bounds: bool,
        target: Option<gj::buffer::Target>,
    ) -> gj::Index<gj::Accessor> {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let (min, max) = if bounds {
            let mut lo = [f32::MAX; 3];
            let mut hi = [f32::MIN; 3];
            for p in v {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
            (Some(serde_json::json!(lo)), Some(serde_json::json!(hi)))
        } else {
            (None, None)
        };
        self.accessor(
            view,
            v.len(),
            gj::accessor::ComponentType::F32,
            gj::accessor::Type::Vec3,
            min,
            max,
        )
    }

    fn mesh(
        &mut self,
        g: &Geometry,
        material: gj::Index<gj::Material>,
        name: String,
    ) -> gj::Index<gj::Mesh> {
        let pos = self.vec3(&g.pos, true, Some(gj::buffer::Target::ArrayBuffer));
        let nrm = self.vec3(&g.nrm, false, Some(gj::buffer::Target::ArrayBuffer));
        let ib: Vec<u8> = g.idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&ib, Some(gj::buffer::Target::ElementArrayBuffer));
        let idx = self.accessor(
            view,
            g.idx.len(),
            gj::accessor::ComponentType::U32,
            gj::accessor::Type::Scalar,
            None,
            None,
        );
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(gj::mesh::Semantic::Positions), pos);
        attributes.insert(Valid(gj::mesh::Semantic::Normals), nrm);
        self.root.push(gj::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name),
            primitives: vec![gj::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(idx),
                material: Some(material),
                mode: Valid(gj::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }
}

/// Colours of the parts (linear RGB), as the 3D player draws them.
fn colour(kind: &str) -> [f32; 4] {
    let srgb = |c: u32| {
        let f = |x: u32| {
            let v = (x & 0xff) as f32 / 255.0;
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        [f(c >> 16), f(c >> 8), f(c), 1.0]
    };
    srgb(match kind {
        "hull" => 0x6b7a4f,
        "turret" => 0x7d8c5c,
        "gun" => 0x4a5236,
        "arm" => 0x555555,
        "road_wheel" => 0x2f2f2f,
        "sprocket" => 0x8a6d3b,
        "crank" => 0x666666,
        "idler" => 0x3c3c3c,
        "roller" => 0x444444,
        "shoe" => 0x9a9a9a,
        _ => 0xaa4444,
    })
}

fn unit(q: &[f32]) -> [f32; 4] {
    let n = q.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
    let n = if n > 0.0 { n } else { 1.0 };
    [
        (q[0] as f64 / n) as f32,
        (q[1] as f64 / n) as f32,
        (q[2] as f64 / n) as f32,
        (q[3] as f64 / n) as f32,
    ]
}

/// The glTF document and binary buffer of `poses` (named `name`).
fn document(poses: &Poses, name: &str) -> Result<(gj::Root, Vec<u8>)> {
    let frames = poses.time.len();
    if frames == 0 {
        return Err(SimError::input(format!(
            "{name}: the pose file has no frame to export"
        )));
    }
    let mut root = gj::Root {
        asset: gj::Asset {
            copyright: None,
            extensions: None,
            extras: Default::default(),
            generator: Some(format!("tankdyn {}", env!("CARGO_PKG_VERSION"))),
            min_version: None,
            version: "2.0".into(),
        },
        ..Default::default()
    };
    let buffer = root.push(gj::Buffer {
        byte_length: USize64(0),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let mut b = Builder {
        root,
        bin: Vec::new(),
        buffer,
    };
    let mut materials: HashMap<String, gj::Index<gj::Material>> = HashMap::new();
    let mut meshes: HashMap<String, gj::Index<gj::Mesh>> = HashMap::new();
    let mut body_nodes = Vec::new();
    for body in &poses.header.bodies {
        let material = *materials.entry(body.kind.clone()).or_insert_with(|| {
            b.root.push(gj::Material {
                name: Some(body.kind.clone()),
                pbr_metallic_roughness: gj::material::PbrMetallicRoughness {
                    base_color_factor: gj::material::PbrBaseColorFactor(colour(&body.kind)),
                    metallic_factor: gj::material::StrengthFactor(0.1),
                    roughness_factor: gj::material::StrengthFactor(0.8),
                    ..Default::default()
                },
                ..Default::default()
            })
        });
        let key = format!("{}:{:?}", body.kind, body.shape);
        let mesh = match meshes.get(&key) {
            Some(m) => *m,
            None => {
                let g = match body.shape {
                    BodyShape::Box { size } => box_geometry(size),
                    BodyShape::Cylinder { radius, length } => cylinder_geometry(radius, length, 32),
                };
                let m = b.mesh(&g, material, format!("{} {}", body.kind, meshes.len()));
                meshes.insert(key, m);
                m
            }
        };
        let shape = b.root.push(gj::Node {
            mesh: Some(mesh),
            name: Some(format!("{} shape", body.name)),
            translation: Some(body.offset.map(|v| v as f32)),
            rotation: Some(gj::scene::UnitQuaternion(unit(
                &body.rotation.map(|v| v as f32),
            ))),
            ..Default::default()
        });
        let k0 = poses.pose(0, body_nodes.len());
        let node = b.root.push(gj::Node {
            children: Some(vec![shape]),
            name: Some(body.name.clone()),
            translation: Some([k0[0], k0[1], k0[2]]),
            rotation: Some(gj::scene::UnitQuaternion(unit(&k0[3..7]))),
            ..Default::default()
        });
        body_nodes.push(node);
    }
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let world = b.root.push(gj::Node {
        children: Some(body_nodes.clone()),
        name: Some(format!("{name} (Z up → glTF Y up)")),
        rotation: Some(gj::scene::UnitQuaternion([-s, 0.0, 0.0, s])),
        ..Default::default()
    });
    let scene = b.root.push(gj::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(name.to_string()),
        nodes: vec![world],
    });
    b.root.scene = Some(scene);

    // the animation: one time accessor, per body a translation and a rotation sampler
    let t0 = poses.time[0];
    let times: Vec<f32> = poses.time.iter().map(|t| (t - t0) as f32).collect();
    let tb: Vec<u8> = times.iter().flat_map(|x| x.to_le_bytes()).collect();
    let tv = b.view(&tb, None);
    let input = b.accessor(
        tv,
        frames,
        gj::accessor::ComponentType::F32,
        gj::accessor::Type::Scalar,
        Some(serde_json::json!([times[0]])),
        Some(serde_json::json!([times[frames - 1]])),
    );
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let n = poses.header.bodies.len() * FLOATS_PER_BODY;
    for (i, node) in body_nodes.iter().enumerate() {
        let mut tr = Vec::with_capacity(frames * 12);
        let mut rot = Vec::with_capacity(frames * 16);
        let mut prev: Option<[f32; 4]> = None;
        for k in 0..frames {
            let p = &poses.poses[k * n + i * FLOATS_PER_BODY..][..FLOATS_PER_BODY];
            for v in &p[..3] {
                tr.extend_from_slice(&v.to_le_bytes());
            }
            // q and −q are one rotation: keep the sign of the previous frame, so that the
            // interpolation between frames takes the short way
            let mut q = unit(&p[3..7]);
            if let Some(pq) = prev {
                if pq.iter().zip(&q).map(|(a, b)| a * b).sum::<f32>() < 0.0 {
                    q = q.map(|v| -v);
                }
            }
            prev = Some(q);
            for v in q {
                rot.extend_from_slice(&v.to_le_bytes());
            }
        }
        for (bytes, type_, path) in [
            (
                tr,
                gj::accessor::Type::Vec3,
                gj::animation::Property::Translation,
            ),
            (
                rot,
                gj::accessor::Type::Vec4,
                gj::animation::Property::Rotation,
            ),
        ] {
            let view = b.view(&bytes, None);
            let output = b.accessor(
                view,
                frames,
                gj::accessor::ComponentType::F32,
                type_,
                None,
                None,
            );
            let sampler = gj::Index::new(samplers.len() as u32);
            samplers.push(gj::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(gj::animation::Interpolation::Linear),
                output,
            });
            channels.push(gj::animation::Channel {
                sampler,
                target: gj::animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node: *node,
                    path: Valid(path),
                },
                extensions: None,
                extras: Default::default(),
            });
        }
    }
    if frames > 1 {
        b.root.push(gj::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some("run".into()),
            samplers,
        });
    }
    while b.bin.len() % 4 != 0 {
        b.bin.push(0);
    }
    b.root.buffers[0].byte_length = USize64(b.bin.len() as u64);
    Ok((b.root, b.bin))
}

/// Writes the run in `folder` (its `poses.bin`) as a binary glTF to `out`.
pub fn write_glb(folder: &Path, out: &Path) -> Result<GlbInfo> {
    let pp = folder.join(tankdyn_sim::poses::FILE);
    if !pp.is_file() {
        return Err(SimError::input(format!(
            "{}: no {} — a multibody run writes it (outputs.pose_rate > 0)",
            folder.display(),
            tankdyn_sim::poses::FILE
        )));
    }
    let poses = tankdyn_sim::poses::read(&pp)?;
    let name = folder
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|s| s.to_string_lossy().to_string()))
        .unwrap_or_else(|| "tankdyn run".into());
    let (root, bin) = document(&poses, &name)?;
    let mut json = root
        .to_vec()
        .map_err(|e| SimError::run(format!("glTF JSON: {e}")))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    std::fs::write(out, &glb)
        .map_err(|e| SimError::io(format!("cannot write {}", out.display()), e))?;
    Ok(GlbInfo {
        bytes: glb.len(),
        bodies: poses.header.bodies.len(),
        frames: poses.time.len(),
        meshes: root.meshes.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle of the shapes faces outwards: its normal (by the winding) points away
    /// from the centre, and along the vertex normals.
    #[test]
    fn shapes_are_closed_and_wound_outwards() {
        for g in [
            box_geometry([2.0, 1.0, 0.5]),
            cylinder_geometry(0.4, 0.3, 16),
        ] {
            assert_eq!(g.idx.len() % 3, 0);
            for t in g.idx.chunks(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| g.pos[i as usize]);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let n = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let centroid = [
                    (a[0] + b[0] + c[0]) / 3.0,
                    (a[1] + b[1] + c[1]) / 3.0,
                    (a[2] + b[2] + c[2]) / 3.0,
                ];
                let out: f32 = (0..3).map(|i| n[i] * centroid[i]).sum();
                assert!(out > 0.0, "triangle {t:?} faces inwards");
                let vn = g.nrm[t[0] as usize];
                assert!(
                    (0..3).map(|i| n[i] * vn[i]).sum::<f32>() > 0.0,
                    "{t:?} against its normal"
                );
            }
        }
    }
}
