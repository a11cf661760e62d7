//! What each body of the multibody vehicle looks like, for a viewer: one simple shape per body
//! (a box or a cylinder), sized from the model itself — the vehicle file's wheel, idler,
//! roller and sprocket radii, the track's width and pitch, the shoe's depth
//! (`multibody.shoe`), and for the bodies without a drawn outline (hull, turret, gun,
//! elevation cylinder and piston) the box of uniform density with the body's mass and
//! inertia. The HTML report's 3D player and the glTF export draw these (`docs/report.md`).

use tankdyn_mbd::BodyId;
use tankdyn_mbd::math::{M3, V3};
use tankdyn_spec::VehicleSpec;

use crate::build::TrackedModel;

/// The part of the vehicle a body is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    Hull,
    Turret,
    Gun,
    Arm,
    Wheel,
    Sprocket,
    Crank,
    Idler,
    Roller,
    Shoe,
    /// Any other body (the elevation cylinder and piston).
    Other,
}

impl BodyKind {
    /// Lower-case name (`road_wheel` for [`BodyKind::Wheel`]).
    pub fn name(self) -> &'static str {
        match self {
            BodyKind::Hull => "hull",
            BodyKind::Turret => "turret",
            BodyKind::Gun => "gun",
            BodyKind::Arm => "arm",
            BodyKind::Wheel => "road_wheel",
            BodyKind::Sprocket => "sprocket",
            BodyKind::Crank => "crank",
            BodyKind::Idler => "idler",
            BodyKind::Roller => "roller",
            BodyKind::Shoe => "shoe",
            BodyKind::Other => "other",
        }
    }
}

/// A body's drawn shape, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with edge lengths along x, y, z [m].
    Box { size: [f64; 3] },
    /// A cylinder about the y axis (a wheel's axle), radius and length along y [m].
    Cylinder { radius: f64, length: f64 },
}

/// One body as a viewer draws it: its shape, placed in the body frame by `offset` [m] and
/// the rotation `rotation` (unit quaternion x, y, z, w, shape frame → body frame).
#[derive(Debug, Clone, PartialEq)]
pub struct VisualBody {
    pub body: BodyId,
    pub name: String,
    pub kind: BodyKind,
    pub shape: Shape,
    pub offset: [f64; 3],
    pub rotation: [f64; 4],
}

/// Edge lengths of the uniform box with mass `m` [kg] and principal moments `j` [kg·m²]:
/// I_xx = m(b² + c²)/12 and so on, solved for the edges (a moment that breaks the triangle
/// inequality gives an edge of 1 cm).
pub fn equivalent_box(m: f64, j: [f64; 3]) -> [f64; 3] {
    let edge = |a: f64, b: f64, c: f64| (6.0 * (a + b - c) / m).max(1e-4).sqrt();
    [
        edge(j[1], j[2], j[0]),
        edge(j[0], j[2], j[1]),
        edge(j[0], j[1], j[2]),
    ]
}

/// The rotation (x, y, z, w) that turns the x axis onto the direction `d`.
fn x_onto(d: V3) -> [f64; 4] {
    let d = d.normalize();
    let x = V3::x();
    let c = x.dot(&d);
    if c < -1.0 + 1e-12 {
        return [0.0, 0.0, 1.0, 0.0];
    }
    let a = x.cross(&d);
    let w = 1.0 + c;
    let n = (a.norm_squared() + w * w).sqrt();
    [a.x / n, a.y / n, a.z / n, w / n]
}

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

/// Every body of `tm` (built from `vehicle`) with its shape, in body order.
pub fn visual_bodies(tm: &TrackedModel, vehicle: &VehicleSpec) -> Vec<VisualBody> {
    let m = &tm.model;
    let prm = &tm.params;
    let rw = vehicle.suspension.road_wheel.radius;
    let track_w = vehicle.track.width;
    let mut kinds: Vec<(BodyKind, Shape, [f64; 3], [f64; 4])> = m
        .bodies
        .iter()
        .map(|b| {
            let j = principal(&b.inertia);
            let kind = match b.name.as_str() {
                "hull" => BodyKind::Hull,
                "turret" => BodyKind::Turret,
                "gun" => BodyKind::Gun,
                _ => BodyKind::Other,
            };
            (
                kind,
                Shape::Box {
                    size: equivalent_box(b.mass, j),
                },
                [0.0; 3],
                IDENTITY,
            )
        })
        .collect();
    let set = |kinds: &mut Vec<(BodyKind, Shape, [f64; 3], [f64; 4])>,
               id: BodyId,
               kind: BodyKind,
               shape: Shape| {
        kinds[id.0 as usize] = (kind, shape, [0.0; 3], IDENTITY);
    };
    // a link drawn as a bar from the far end through its CG to the body it carries
    let link = |kinds: &mut Vec<(BodyKind, Shape, [f64; 3], [f64; 4])>,
                id: BodyId,
                to: BodyId,
                kind: BodyKind,
                thickness: f64| {
        let (a, b) = (&m.bodies[id.0 as usize], &m.bodies[to.0 as usize]);
        let d: V3 = a.r0.transpose() * (b.x0 - a.x0);
        let len = 2.0 * d.norm();
        kinds[id.0 as usize] = (
            kind,
            Shape::Box {
                size: [len.max(thickness), thickness, thickness],
            },
            [0.0; 3],
            if d.norm() > 1e-9 { x_onto(d) } else { IDENTITY },
        );
    };
    for s in &tm.sides {
        for (&arm, &wheel) in s.arms.iter().zip(&s.wheels) {
            link(&mut kinds, arm, wheel, BodyKind::Arm, 0.12);
            set(
                &mut kinds,
                wheel,
                BodyKind::Wheel,
                Shape::Cylinder {
                    radius: rw,
                    length: vehicle.suspension.road_wheel.width,
                },
            );
        }
        set(
            &mut kinds,
            s.sprocket,
            BodyKind::Sprocket,
            Shape::Cylinder {
                radius: s.pitch_radius,
                length: 0.6 * track_w,
            },
        );
        link(&mut kinds, s.crank, s.idler, BodyKind::Crank, 0.10);
        set(
            &mut kinds,
            s.idler,
            BodyKind::Idler,
            Shape::Cylinder {
                radius: prm.idler_radius,
                length: 0.6 * track_w,
            },
        );
        for &r in &s.rollers {
            set(
                &mut kinds,
                r,
                BodyKind::Roller,
                Shape::Cylinder {
                    radius: prm.roller_radius,
                    length: 0.5 * track_w,
                },
            );
        }
        for &sh in &s.shoes {
            // the shoe's frame: x along the track between its pins, z towards the wheels; the
            // guide face `guide_offset` above the pin line, the ground face `ground_offset`
            // below it
            let depth = prm.guide_offset + prm.ground_offset;
            kinds[sh.0 as usize] = (
                BodyKind::Shoe,
                Shape::Box {
                    size: [0.95 * vehicle.track.pitch, track_w, depth],
                },
                [0.0, 0.0, 0.5 * (prm.guide_offset - prm.ground_offset)],
                IDENTITY,
            );
        }
    }
    m.bodies
        .iter()
        .zip(kinds)
        .enumerate()
        .map(|(i, (b, (kind, shape, offset, rotation)))| VisualBody {
            body: BodyId(i as u32),
            name: b.name.clone(),
            kind,
            shape,
            offset,
            rotation,
        })
        .collect()
}

/// The diagonal of an inertia tensor (the builder's bodies carry small products at most).
fn principal(j: &M3) -> [f64; 3] {
    [j[(0, 0)], j[(1, 1)], j[(2, 2)]]
}

/// A body's pose: CG position [m] (world) and rotation body → world as a unit quaternion
/// (x, y, z, w).
pub fn pose(data: &tankdyn_mbd::Data, b: BodyId) -> ([f64; 3], [f64; 4]) {
    let x = data.position(b);
    let q = nalgebra::UnitQuaternion::from_matrix(&data.rotation(b));
    let c = q.coords; // (i, j, k, w)
    ([x.x, x.y, x.z], [c.x, c.y, c.z, c.w])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The equivalent box gives back the box it was computed from.
    #[test]
    fn equivalent_box_of_a_uniform_box_is_that_box() {
        let (m, a, b, c) = (1200.0, 6.95, 3.4, 1.2);
        let j = [
            m * (b * b + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + b * b) / 12.0,
        ];
        let s = equivalent_box(m, j);
        for (got, want) in s.iter().zip([a, b, c]) {
            assert!((got - want).abs() < 1e-9, "{s:?}");
        }
    }

    #[test]
    fn x_onto_turns_x_onto_the_direction() {
        for d in [
            V3::new(0.3, 0.0, -0.4),
            V3::new(-1.0, 0.0, 0.0),
            V3::new(0.0, 2.0, 1.0),
        ] {
            let [x, y, z, w] = x_onto(d);
            let q =
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let r = q * V3::x();
            assert!((r - d.normalize()).norm() < 1e-12, "{d:?} → {r:?}");
        }
    }
}
