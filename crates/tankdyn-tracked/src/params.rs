//! Parameters of the multibody tracked vehicle that the vehicle file does not give, with
//! their defaults and provenance. All EST unless stated: no public T-72 drawing gives them;
//! they are chosen to be consistent with the vehicle file (wheel radius, pitch, shoe count)
//! and, where Chrono's Marder/M113 models give a figure (../shared/reference/DATA.md §2), on
//! that scale. Positions are in the hull frame (ISO 8855, origin mid-wheelbase at the
//! wheel-centre height), x and z only (each side's track lies in the plane y = ±spacing/2).

use tankdyn_mbd::{ContactJacobian, PenaltyLaw};

/// The track tensioner at the idler crank. Forces and stiffnesses are given at the idler axle,
/// tangent to the crank circle (the builder multiplies by the crank length for the torsion
/// element at the crank pivot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tensioner {
    /// A locked mechanical adjuster (default). The T-72's idler crank is set by a screw/worm
    /// adjuster and is rigid once set — no tensioner spring (the idler is not
    /// spring-loaded); the static track tension is what the adjusting leaves. Modelled as a
    /// stiff torsion element whose preload is the adjusting: the builder sets the crank's
    /// reference angle so that the span tension at the idler would be `pretension` for a track
    /// whose only compliance is its pin bushings in series (n_shoes/k_bushing); sag, contact
    /// and wheel deflections change the settled value a little (reported by the rig test).
    Locked {
        /// Static span tension at the idler [N]; `None`: the span tension that Chrono's
        /// Marder convention (an idler force of 10 % of the vehicle weight, DATA.md §2) gives
        /// with this crank's moment balance (T-72: 24.4 kN nominal; settles at 21.1 kN on the
        /// rig, 14.4 kN at rest on the ground). EST: no public T-72 figure.
        pretension: Option<f64>,
        /// Stiffness [N/m] at the idler. EST: a steel crank (0.25 m) on a worm-gear adjuster,
        /// 10⁸ N/m (≈ 0.2 mm at 20 kN).
        stiffness: f64,
        /// Damping [N·s/m] at the idler. EST: structural, ζ ≈ 0.2 on the idler's mass.
        damping: f64,
    },
    /// A preloaded spring at the idler (Chrono's Marder/M113 models).
    Spring {
        /// Force at the idler [N]; `None`: 10 % of the vehicle weight (Chrono's Marder,
        /// DATA.md §2).
        force: Option<f64>,
        /// Stiffness [N/m] (2·10⁶, Chrono's Marder, DATA.md §2) and damping [N·s/m] (EST).
        stiffness: f64,
        damping: f64,
    },
}

impl Default for Tensioner {
    fn default() -> Self {
        Tensioner::Locked {
            pretension: None,
            stiffness: 1.0e8,
            damping: 5.0e4,
        }
    }
}

impl Tensioner {
    /// Chrono's Marder tensioner spring (DATA.md §2): 10 % of the weight, 2·10⁶ N/m; damping EST.
    pub fn marder_spring() -> Self {
        Tensioner::Spring {
            force: None,
            stiffness: 2.0e6,
            damping: 5.0e4,
        }
    }
}

/// Everything the builder needs beyond [`tankdyn_spec::VehicleSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedParams {
    // --- sprocket (rear, driven)
    /// Sprocket centre (x, z) [m]. EST: behind the last road wheel with the track's rear
    /// run rising (T-72 photographs: raised rear sprocket).
    pub sprocket_centre: [f64; 2],
    /// Number of teeth [-]. EST; the pitch radius follows from it and the pitch:
    /// r_p = p/(2 sin(π/n)) (0.308 m for 14 teeth at 0.137 m).
    pub sprocket_teeth: u32,
    /// Sprocket moment of inertia about its axle [kg·m²], including the final drive's
    /// reflected inertia. EST.
    pub sprocket_inertia: f64,
    /// The engine's and gearbox's inertia reflected to each sprocket, J_e·G²/2 [kg·m²], added
    /// to the sprocket's about its axle. It matters only when the sprocket is driven by a
    /// torque (`Drive::SprocketTorque`, `Drive::VehicleSpeed`): a prescribed sprocket speed
    /// overrides it. EST: J_e ≈ 2.5 kg·m² (crankshaft and flywheel of the T-72's 780 hp V-12),
    /// G = engine / sprocket speed ≈ 209 / 18.0 rad/s = 11.6 at 20 km/h, shared by the two
    /// sprockets: 168 kg·m² (docs/tracked.md, S1.13).
    pub driveline_inertia: f64,
    /// Pin radius [m]. EST.
    pub pin_radius: f64,
    /// Clearance of a seated pin to each tooth [m]. EST.
    pub tooth_clearance: f64,
    // --- idler on its crank (front)
    /// Idler centre before closing the track (x, z) [m]; the builder moves it along x so
    /// that the N shoes close exactly (tension-consistent closure). EST.
    pub idler_centre: [f64; 2],
    /// Idler tyre radius [m]. EST (a little smaller than the road wheel, as on the T-72).
    pub idler_radius: f64,
    /// Crank length (pivot to idler axle) [m] and its direction from the pivot to the axle
    /// (angle from +x towards +z) [rad]. EST.
    pub crank_length: f64,
    pub crank_angle: f64,
    /// The tensioner at the idler crank (see [`Tensioner`]).
    pub tensioner: Tensioner,
    /// Time over which a locked adjuster is wound up to its setting at the start of the
    /// settling, (1 − cos)/2 [s] (at most half the settling time; 0: a step). Default 0:
    /// with a 0.5–1 s ramp the vehicle's stick-friction anchors settled slightly asymmetric
    /// (left/right wheel loads 1.4·10⁻³ apart) and the 0.7 Hz surge–pitch mode still rang at
    /// 2 s; the rig's bottom run rests on its floor, so the step does not ring it.
    pub adjusting_time: f64,
    // --- support rollers
    /// Roller centres x [m] (one per roller; the vehicle file gives the count) and their
    /// common height z [m]; EST: between stations 1–2, 3–4, 5–6, just under the top run.
    pub roller_x: Vec<f64>,
    pub roller_z: f64,
    pub roller_radius: f64,
    // --- track shoe
    /// Height of the guide face (where the wheels roll) above the pin line, towards the
    /// wheels [m]. EST.
    pub guide_offset: f64,
    /// Depth of the ground face below the pin line [m]. EST.
    pub ground_offset: f64,
    /// Pin bushing: translational stiffness and damping [N/m, N·s/m] (issue: 10⁷–10⁸; Chrono
    /// M113 3.5·10⁷), bending/twist stiffness about the shoe's x and z [N·m/rad], stiffness
    /// about the pin axis [N·m/rad] (rubber-metal hinge; Chrono M113 K_rot 300) and
    /// rotational damping [N·m·s/rad]. EST.
    pub bushing_stiffness: f64,
    pub bushing_damping: f64,
    pub bushing_bending: f64,
    pub bushing_torsion: f64,
    pub bushing_rot_damping: f64,
    // --- contacts (S1.5 laws)
    /// Road wheel, roller and idler tyres on the guide face. EST: 3.4 mm at the static
    /// wheel load of ~34 kN with e = 1.5.
    pub wheel_contact: PenaltyLaw,
    /// Guide horns (between the twin road wheels, idler and roller rims): lateral play [m],
    /// stiffness [N/m] and damping [N·s/m]. EST.
    pub horn_gap: f64,
    pub horn_stiffness: f64,
    pub horn_damping: f64,
    /// Sprocket teeth on pins (base distance set per contact). EST.
    pub tooth_contact: PenaltyLaw,
    /// Ground on each of the shoe's ground points (base distance 0). EST: hard ground,
    /// ~3 mm under a wheel.
    pub ground_contact: PenaltyLaw,
    /// Ground points per shoe along x and across y [-] (2 × 2 default).
    pub ground_points: [usize; 2],
    /// Coulomb friction of shoe on ground [-] (EST: steel track on dry road/soil 0.6–0.9) and
    /// the stick-slip regularisation velocity [m/s].
    pub ground_friction: f64,
    pub slip_velocity: f64,
    /// Elastic stick of the shoe on the ground: tangential stiffness [N/m] and damping
    /// [N·s/m] per ground point (0 = regularised Coulomb only). EST: of the order of the
    /// normal ground stiffness.
    pub stick_stiffness: f64,
    pub stick_damping: f64,
    // --- gun (S1.2: trunnion, elevation cylinder)
    /// Stiffness [N·m/rad] and damping [N·m·s/rad] of the locked elevation drive about the
    /// trunnion axis — the hydraulic cylinder's oil column seen at the trunnion — and the
    /// trunnion friction as a viscous torque. EST.
    pub elevation_stiffness: f64,
    pub elevation_damping: f64,
    /// Elevation cylinder body and piston-with-rod masses [kg] (taken out of the turret's
    /// mass). EST: an Ø 80 mm bore (the file's 5·10⁻³ m² piston) steel cylinder ~0.5 m long
    /// with its mounts ≈ 30 kg; piston with rod ≈ 10 kg.
    pub cylinder_mass: f64,
    pub piston_mass: f64,
    /// Damping of the locked cylinder along its axis [N·s/m]. EST: the former equivalent
    /// trunnion damping 2·10⁴ N·m·s/rad over the 0.3 m lever squared (2.2·10⁵), i.e. oil
    /// friction, seal drag and the closed valve's leakage.
    pub cylinder_damping: f64,
    /// Regularisation rate of the trunnion's Coulomb friction [rad/s]: below it the
    /// friction is viscous with slope M_c/ω_s. EST: 10⁻³ rad/s (0.06 °/s, below the
    /// 0.05–3.5 °/s guidance rates of DATA.md §1 only at its lower end).
    pub trunnion_slip_rate: f64,
    // --- solver
    /// Integration step [s] (generalised-α). 1 ms: ωh ≈ 2 for a shoe on its bushings.
    pub step: f64,
    /// Numerical damping ρ∞ [-].
    pub rho_inf: f64,
    /// Newton tolerance [m, rad].
    pub tolerance: f64,
    /// How the wheel–shoe and sprocket–pin contacts enter Newton's iteration matrix.
    /// `BlockDiagonal` (default) keeps the hub bodies (wheels, rollers, idler, sprocket: each
    /// may touch any shoe of its side) out of the sparsity pattern; `Coupled` is the exact
    /// linearisation with every wheel–shoe pair in the pattern (see docs/tracked.md, numerics).
    pub contact_jacobian: ContactJacobian,
    /// Modified Newton refactorises when an iteration shrinks the correction by less than
    /// this factor (engine `SolverSpec::refactor_ratio`; see docs/tracked.md, numerics).
    pub refactor_ratio: f64,
    /// Engine broad phase for the contacts (`SolverSpec::broad_phase`).
    pub broad_phase: bool,
    /// Newton's stopping test (engine `SolverSpec::convergence`): `Contraction` accepts an
    /// iterate whose error estimated from the contraction rate is within the tolerance.
    pub convergence: tankdyn_mbd::Convergence,
    /// Sparse LU of the iteration matrix (engine `SolverSpec::linear_solver`).
    pub linear_solver: tankdyn_mbd::LinearSolver,
}

impl Default for TrackedParams {
    fn default() -> Self {
        Self {
            sprocket_centre: [-2.80, 0.15],
            sprocket_teeth: 14,
            sprocket_inertia: 20.0,
            driveline_inertia: 168.0,
            pin_radius: 0.02,
            tooth_clearance: 0.001,
            idler_centre: [2.85, 0.10],
            idler_radius: 0.30,
            crank_length: 0.25,
            crank_angle: 60f64.to_radians(),
            tensioner: Tensioner::default(),
            adjusting_time: 0.0,
            roller_x: vec![1.58, 0.0, -1.58],
            roller_z: 0.40,
            roller_radius: 0.12,
            guide_offset: 0.03,
            ground_offset: 0.07,
            bushing_stiffness: 5.0e7,
            bushing_damping: 5.0e4,
            bushing_bending: 1.0e5,
            bushing_torsion: 300.0,
            bushing_rot_damping: 50.0,
            wheel_contact: PenaltyLaw {
                stiffness: 2.0e8,
                damping: 5.0e3,
                exponent: 1.5,
                base_distance: 0.0,
                damping_ramp: 5.0e-4,
            },
            horn_gap: 0.01,
            horn_stiffness: 1.0e7,
            horn_damping: 2.0e3,
            tooth_contact: PenaltyLaw {
                stiffness: 1.0e8,
                damping: 2.0e3,
                exponent: 1.0,
                base_distance: 0.0,
                damping_ramp: 1.0e-4,
            },
            ground_contact: PenaltyLaw {
                stiffness: 1.0e6,
                damping: 2.0e3,
                exponent: 1.0,
                base_distance: 0.0,
                damping_ramp: 5.0e-4,
            },
            ground_points: [2, 2],
            ground_friction: 0.8,
            slip_velocity: 0.02,
            stick_stiffness: 1.0e6,
            stick_damping: 2.0e3,
            elevation_stiffness: 5.0e6,
            elevation_damping: 2.0e4,
            cylinder_mass: 30.0,
            piston_mass: 10.0,
            cylinder_damping: 2.2e5,
            trunnion_slip_rate: 1.0e-3,
            step: 1e-3,
            rho_inf: 0.8,
            tolerance: 1e-6,
            contact_jacobian: ContactJacobian::BlockDiagonal,
            refactor_ratio: 0.5,
            broad_phase: true,
            convergence: tankdyn_mbd::Convergence::Contraction,
            linear_solver: tankdyn_mbd::LinearSolver::Supernodal,
        }
    }
}

impl TrackedParams {
    /// Sprocket pitch radius r_p = p/(2 sin(π/n)) [m].
    pub fn pitch_radius(&self, pitch: f64) -> f64 {
        pitch / (2.0 * (std::f64::consts::PI / self.sprocket_teeth as f64).sin())
    }
}
