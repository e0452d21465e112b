//! The RON scene format: every field, its default and its unit.

use serde::{Deserialize, Serialize};
use sph_kernels::KernelKind;
use sph_neighbors::{NeighborKind, StepSize};
use sph_physics::plugins::{DensityDiffusion, ViscosityForm};
use sph_physics::{DensityEstimate, EosKind, IntegratorKind, SolverTolerances, TimeStepControl};

/// Floating-point precision of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Precision {
    /// 32-bit.
    F32,
    /// 64-bit (default).
    #[default]
    F64,
}

fn default_dimension() -> usize {
    2
}
fn default_neighbors() -> NeighborKind {
    NeighborKind::Auto
}
fn default_h_over_dx() -> f64 {
    1.3
}
fn default_rho0() -> f64 {
    1000.0
}
fn default_gamma() -> f64 {
    7.0
}
fn default_layers() -> usize {
    3
}
fn default_true() -> bool {
    true
}
fn default_interval() -> f64 {
    0.1
}
fn default_conductivity() -> f64 {
    0.6
}
fn default_heat_capacity() -> f64 {
    4186.0
}
fn default_temperature() -> f64 {
    293.15
}
fn default_surface_tension() -> f64 {
    0.0728
}
fn default_shift_coefficient() -> f64 {
    4.0
}
fn default_max_shift() -> f64 {
    0.05
}

/// A scene: what to simulate and how. Unknown fields are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A name for logs and output (default: the file name).
    #[serde(default)]
    pub name: String,
    /// Spatial dimension, 2 or 3 (default 2).
    #[serde(default = "default_dimension")]
    pub dimension: usize,
    /// F32 or F64 (default F64).
    #[serde(default)]
    pub precision: Precision,
    /// Particle spacing dx (m).
    pub spacing: f64,
    /// The smoothing kernel (default WendlandC2).
    #[serde(default)]
    pub kernel: KernelKind,
    /// h/dx (default 1.3).
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// Neighbour strategy (default `Auto`: the stored list when it fits 2 GB, else the grid).
    #[serde(default = "default_neighbors")]
    pub neighbors: NeighborKind,
    /// Bounding box (default: none). Fluid particles leaving it across a non-periodic face
    /// are excluded from the run and recorded in `OUT/excluded.csv`.
    #[serde(default)]
    pub domain: Option<DomainSpec>,
    /// The limits checked after every step, and the speed limit of exclusion (default: see
    /// [`GuardSpec`]).
    #[serde(default)]
    pub guards: GuardSpec,
    /// The fluid's material.
    #[serde(default)]
    pub material: MaterialSpec,
    /// Body-force acceleration (m/s²), one entry per dimension (default 0).
    #[serde(default)]
    pub gravity: Vec<f64>,
    /// Fluid blocks.
    pub fluid: Vec<FluidSpec>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// The physics plugins, in the order they run within a stage.
    pub physics: Vec<PluginSpec>,
    /// Fuse `PressureForce` with a directly following `ArtificialViscosity` (or
    /// `LaminarViscosity`) into one neighbour sweep, with the continuity equation in it where
    /// `build::fused_continuity` allows (default true; false runs one sweep each, for
    /// comparison).
    #[serde(default = "default_true")]
    pub fuse_forces: bool,
    /// Sort the particles in memory into Morton order of cells of edge h before every
    /// `reorder_every`-th step, for cache-friendly neighbour loops (default: never). Results
    /// are bit-identical either way; only the order of the points in the output changes.
    #[serde(default)]
    pub reorder_every: Option<u64>,
    /// The integrator (default PredictorCorrector; ignored with an implicit pressure solver,
    /// which takes semi-implicit Euler steps).
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// The pressure solver (default `Wcsph`: the equation of state and pressure force of the
    /// physics list). `Dfsph(..)` or `Iisph(..)` solve for the pressure instead; the physics
    /// list then holds no density, equation-of-state, pressure-force or wall-pressure plugin.
    #[serde(default)]
    pub pressure_solver: PressureSolverSpec,
    /// Time-step control (default Adaptive(cfl: 0.25, force: 0.25, viscous: 0.125)).
    #[serde(default)]
    pub time_step: TimeStepControl,
    /// Simulated end time (s).
    pub end_time: f64,
    /// Output frames.
    #[serde(default)]
    pub output: OutputSpec,
    /// Probes: time series written to `OUT/probes/NAME.csv` (see [`crate::probes`]).
    #[serde(default)]
    pub probes: Vec<crate::probes::ProbeSpec>,
}

impl Scene {
    /// Switches a weakly-compressible scene to `solver`: drops the plugins the solver replaces
    /// (density, equation of state, pressure force, wall pressure), starts the fluid at rest
    /// density (an incompressible fluid has no hydrostatic compression) and takes the time
    /// step from the flow speed, `Adaptive(cfl: 0.4, force: 0.02, viscous: 0.125)`: cfl as
    /// SPlisHSPlasH's 0.4 d/|v|, and the force condition `dt ≤ 0.02 √(h/g)`, which keeps the
    /// compression gravity adds per step within a few Jacobi iterations. Smaller steps cost
    /// less here, measured on the 3D dam break (7 936 particles, DFSPH, to 0.4 s): `force:
    /// 0.02` took 372 steps, 5.6 iterations a step, 97 s; 0.05 took 149, 27.5, 122 s; 0.25 took
    /// 88, 57.9, 127 s and missed the density tolerance. `Wcsph` leaves the scene as it is.
    pub fn use_pressure_solver(&mut self, solver: PressureSolverSpec) {
        if !solver.is_implicit() {
            return;
        }
        self.pressure_solver = solver;
        self.physics.retain(|p| !p.is_weakly_compressible_pressure());
        for f in &mut self.fluid {
            if let FluidSpec::Block { hydrostatic, mass, .. } = f {
                *hydrostatic = false;
                *mass = ParticleMass::Rest;
            }
        }
        self.time_step = TimeStepControl::Adaptive { cfl: 0.4, force: 0.02, viscous: 0.125 };
    }
}

impl PluginSpec {
    /// Whether the plugin belongs to the weakly-compressible pressure, which an implicit
    /// pressure solver replaces: the density (summation, continuity), the equation of state,
    /// the pressure force and the walls' pressure (Adami, dynamic boundary).
    pub fn is_weakly_compressible_pressure(&self) -> bool {
        matches!(
            self,
            PluginSpec::SummationDensity
                | PluginSpec::Continuity { .. }
                | PluginSpec::EquationOfState
                | PluginSpec::PressureForce
                | PluginSpec::AdamiWall
                | PluginSpec::DynamicBoundary
        )
    }
}

/// The pressure solver of a scene (see `sph_physics::solvers`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PressureSolverSpec {
    /// Weakly compressible: the physics list's `EquationOfState` and `PressureForce`.
    #[default]
    Wcsph,
    /// Divergence-free SPH (Bender & Koschier 2017).
    Dfsph {
        /// Density and divergence tolerances, iteration limits (defaults: 0.01%, 0.1%, 100, 2).
        #[serde(default)]
        tolerances: SolverTolerances,
        /// The largest time step (s); the flow-speed CFL condition gives none at rest (0.005).
        #[serde(default = "default_max_dt")]
        max_dt: f64,
        /// Where the density comes from: `Hybrid` (default: the summation density, but a free
        /// surface keeps the density the last solve predicted) or `Summation`.
        #[serde(default)]
        density: DensityEstimate,
        /// The spectral-radius estimate ρ in (0, 1) of the Chebyshev acceleration of the
        /// Jacobi iterations, e.g. `Some(0.95)`: fewer iterations, a noisier pressure field
        /// and a column at rest that creeps (docs/theory.md); `None` (default) for plain
        /// relaxed Jacobi.
        #[serde(default)]
        chebyshev: Option<f64>,
        /// The Jacobi relaxation factor ω of both solves, in (0, 1); `None` (default) takes
        /// `min(0.5, 1.5/λ_max)` from the kernel's lattice spectrum. Jacobi diverges for
        /// `ω λ_max ≥ 2` (λ_max = 2.8 for the cubic spline at h/dx 1.0 in 3D, 4.2 for
        /// Wendland C2 at 1.3; docs/theory.md, "Relaxation").
        #[serde(default)]
        omega: Option<f64>,
    },
    /// Implicit incompressible SPH (Ihmsen et al. 2014).
    Iisph {
        /// Density tolerance and iteration limits (defaults: 0.01%, 100, 2).
        #[serde(default)]
        tolerances: SolverTolerances,
        /// The largest time step (s) (0.005).
        #[serde(default = "default_max_dt")]
        max_dt: f64,
        /// Where the density comes from (as `Dfsph`'s).
        #[serde(default)]
        density: DensityEstimate,
        /// The Chebyshev acceleration (as `Dfsph`'s; `None` by default).
        #[serde(default)]
        chebyshev: Option<f64>,
        /// The Jacobi relaxation factor ω (as `Dfsph`'s; `None` by default).
        #[serde(default)]
        omega: Option<f64>,
    },
}

/// A pressure solver named on the command line (`--solver`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverChoice {
    /// The scene's own (weakly compressible) pressure.
    Wcsph,
    /// DFSPH with default tolerances.
    Dfsph,
    /// IISPH with default tolerances.
    Iisph,
}

fn default_max_dt() -> f64 {
    0.005
}

impl PressureSolverSpec {
    /// The solver of `choice` with default tolerances and `max_dt`.
    pub fn of(choice: SolverChoice) -> Self {
        let (tolerances, max_dt, density, chebyshev, omega) =
            (SolverTolerances::default(), default_max_dt(), DensityEstimate::default(), None, None);
        match choice {
            SolverChoice::Wcsph => PressureSolverSpec::Wcsph,
            SolverChoice::Dfsph => PressureSolverSpec::Dfsph { tolerances, max_dt, density, chebyshev, omega },
            SolverChoice::Iisph => PressureSolverSpec::Iisph { tolerances, max_dt, density, chebyshev, omega },
        }
    }
    /// Sets an implicit solver's tolerances (nothing for `Wcsph`).
    pub fn set_tolerances(&mut self, t: SolverTolerances) {
        if let PressureSolverSpec::Dfsph { tolerances, .. } | PressureSolverSpec::Iisph { tolerances, .. } = self {
            *tolerances = t;
        }
    }
    /// Whether the pressure comes from an implicit solve.
    pub fn is_implicit(&self) -> bool {
        !matches!(self, PressureSolverSpec::Wcsph)
    }
    /// The size of the solver's steps, which sets the skin of the stored list that
    /// [`NeighborKind::Auto`] picks: the acoustic CFL step for `Wcsph`, the flow CFL step
    /// for the implicit solvers.
    pub fn step_size(&self) -> StepSize {
        if self.is_implicit() { StepSize::Flow } else { StepSize::Acoustic }
    }
}

/// The bounding box of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner (m).
    pub lo: Vec<f64>,
    /// Upper corner (m).
    pub hi: Vec<f64>,
    /// Periodic axes (default none).
    #[serde(default)]
    pub periodic: Vec<bool>,
}

fn default_density_ratio() -> (f64, f64) {
    (0.001, 2.0)
}
fn default_max_cfl() -> f64 {
    1.0
}

/// What stops a run, and what excludes a particle from it (see `sph_physics::guards`).
///
/// After every step the run stops with an error naming the particle, field, value, step and
/// time — after writing a final frame and a checkpoint of the last good state — if a field is
/// NaN or infinite, a fluid density leaves `density_ratio × ρ0`, the time-step control's step
/// falls below `min_dt`, or the step taken broke `max_cfl`. Fluid particles faster than
/// `max_speed`, or outside the domain, are excluded instead and the run goes on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    /// The band `(min, max)` of ρ/ρ0 for every fluid particle (default (0.001, 2.0)).
    #[serde(default = "default_density_ratio")]
    pub density_ratio: (f64, f64),
    /// The smallest step the adaptive control may choose (s). Default: 10⁻³ of the acoustic
    /// step at rest, `cfl h / c0`; none with a fixed step.
    #[serde(default)]
    pub min_dt: Option<f64>,
    /// The largest acoustic CFL number `(c0 + |v|max) dt / h` of a step (default 1).
    #[serde(default = "default_max_cfl")]
    pub max_cfl: f64,
    /// Fluid particles faster than this are excluded (m/s; default c0, the speed of sound:
    /// the weakly-compressible model does not hold beyond it).
    #[serde(default)]
    pub max_speed: Option<f64>,
}

impl Default for GuardSpec {
    fn default() -> Self {
        Self { density_ratio: default_density_ratio(), min_dt: None, max_cfl: default_max_cfl(), max_speed: None }
    }
}

/// Material constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Rest density ρ0 (kg/m^d, default 1000).
    #[serde(default = "default_rho0")]
    pub rho0: f64,
    /// Speed of sound c0 (m/s). Default: 10 × `expected_max_speed`.
    #[serde(default)]
    pub c0: Option<f64>,
    /// The largest flow speed expected (m/s), from which c0 = 10 U_max (Monaghan 1994).
    #[serde(default)]
    pub expected_max_speed: Option<f64>,
    /// Tait exponent γ (default 7).
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// Background pressure (Pa, default 0).
    #[serde(default)]
    pub background_pressure: f64,
    /// Equation of state (default Tait).
    #[serde(default)]
    pub eos: EosKind,
    /// Kinematic viscosity ν (m²/s, default 0).
    #[serde(default)]
    pub nu: f64,
    /// Thermal conductivity k (W m⁻¹ K⁻¹, default 0.6, water), for `HeatConduction`.
    #[serde(default = "default_conductivity")]
    pub conductivity: f64,
    /// Specific heat capacity c_p (J kg⁻¹ K⁻¹, default 4186, water).
    #[serde(default = "default_heat_capacity")]
    pub heat_capacity: f64,
    /// Initial temperature of the fluid (K, default 293.15).
    #[serde(default = "default_temperature")]
    pub temperature: f64,
    /// Surface-tension coefficient σ (N/m in 3D, N in 2D; default 0.0728, water–air).
    #[serde(default = "default_surface_tension")]
    pub surface_tension: f64,
}

impl Default for MaterialSpec {
    fn default() -> Self {
        Self {
            rho0: default_rho0(),
            c0: None,
            expected_max_speed: None,
            gamma: default_gamma(),
            background_pressure: 0.0,
            eos: EosKind::Tait,
            nu: 0.0,
            conductivity: default_conductivity(),
            heat_capacity: default_heat_capacity(),
            temperature: default_temperature(),
            surface_tension: default_surface_tension(),
        }
    }
}

/// A source of fluid particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FluidSpec {
    /// A box `[lo, hi]` filled on a lattice of the scene's spacing, first particle at
    /// `lo + dx/2`.
    Block {
        /// Lower corner (m).
        lo: Vec<f64>,
        /// Upper corner (m).
        hi: Vec<f64>,
        /// Initial velocity (m/s, default 0).
        #[serde(default)]
        velocity: Vec<f64>,
        /// Start with the hydrostatic density of a free surface at the block's top (default
        /// true; needs gravity). An implicit pressure solver's fluid starts at ρ0 whatever
        /// this says: it is incompressible.
        #[serde(default = "default_true")]
        hydrostatic: bool,
        /// The particle mass (default `Rest`).
        #[serde(default)]
        mass: ParticleMass,
        /// An analytic initial flow added to `velocity` (default none).
        #[serde(default)]
        flow: Option<FlowProfile>,
        /// Initial temperature (K; default the material's).
        #[serde(default)]
        temperature: Option<f64>,
        /// Thermal conductivity of this block's fluid (default the material's).
        #[serde(default)]
        conductivity: Option<f64>,
        /// Heat capacity of this block's fluid (default the material's).
        #[serde(default)]
        heat_capacity: Option<f64>,
        /// Colour (phase indicator) of this block for surface tension (default 0).
        #[serde(default)]
        colour: f64,
        /// Keep only the lattice points inside this shape (a ball, a cylinder, …; default:
        /// the whole box).
        #[serde(default)]
        shape: Option<Shape>,
    },
    /// One particle at each point of a point file: CSV, VTK XML (`.vtp`, `.vtu`) or legacy
    /// VTK (`.vtk`) (see [`crate::points`]; a relative path is relative to the scene file),
    /// of volume `dx^d` and the material's density.
    Points {
        /// The point file.
        file: String,
        /// Initial velocity (m/s, default 0).
        #[serde(default)]
        velocity: Vec<f64>,
        /// Initial temperature (K; default the material's).
        #[serde(default)]
        temperature: Option<f64>,
        /// Thermal conductivity (default the material's).
        #[serde(default)]
        conductivity: Option<f64>,
        /// Heat capacity (default the material's).
        #[serde(default)]
        heat_capacity: Option<f64>,
        /// Colour (phase indicator, default 0).
        #[serde(default)]
        colour: f64,
    },
}

impl FluidSpec {
    /// The block's optional thermal properties: (temperature, conductivity, heat capacity).
    pub fn thermal(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        match self {
            FluidSpec::Block { temperature, conductivity, heat_capacity, .. }
            | FluidSpec::Points { temperature, conductivity, heat_capacity, .. } => {
                (*temperature, *conductivity, *heat_capacity)
            }
        }
    }
}

/// A shape that selects the lattice points of a fluid block or a wall box:
/// `Block(lo, hi, shape: Some(Sphere(center: [0.5, 0.5], radius: 0.2)))`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// `|x − center| ≤ radius`: a disc in 2D, a ball in 3D.
    Sphere {
        /// Centre (m).
        center: Vec<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// Within `radius` of the line through `center` along the coordinate axis `axis`
    /// (0 = x, 1 = y, 2 = z): a cylinder in 3D, a strip in 2D.
    Cylinder {
        /// A point on the axis (m).
        center: Vec<f64>,
        /// The axis (0, 1 or 2).
        axis: usize,
        /// Radius (m).
        radius: f64,
    },
    /// `inner ≤ |x − center| ≤ outer`: a spherical (circular) shell, e.g. a round container.
    Shell {
        /// Centre (m).
        center: Vec<f64>,
        /// Inner radius (m).
        inner: f64,
        /// Outer radius (m).
        outer: f64,
    },
    /// The points not in the shape (a cavity in a block).
    Outside(std::boxed::Box<Shape>),
}

impl Shape {
    /// Whether the point `x` is in the shape.
    pub fn contains(&self, x: &[f64]) -> bool {
        let dist = |c: &[f64], skip: Option<usize>| {
            x.iter()
                .zip(c)
                .enumerate()
                .filter(|(k, _)| Some(*k) != skip)
                .map(|(_, (a, b))| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        match self {
            Shape::Sphere { center, radius } => dist(center, None) <= *radius,
            Shape::Cylinder { center, axis, radius } => dist(center, Some(*axis)) <= *radius,
            Shape::Shell { center, inner, outer } => (*inner..=*outer).contains(&dist(center, None)),
            Shape::Outside(s) => !s.contains(x),
        }
    }

    /// Checks the shape for a `d`-dimensional scene: the message says what is wrong.
    pub fn check(&self, d: usize) -> Result<(), String> {
        let point = |c: &Vec<f64>| c.len() == d && c.iter().all(|v| v.is_finite());
        let positive = |r: f64| r.is_finite() && r > 0.0;
        match self {
            Shape::Sphere { center, radius } if !(point(center) && positive(*radius)) => Err(format!(
                "Sphere needs a centre of {d} finite coordinates and a radius > 0, got {center:?}, {radius}"
            )),
            Shape::Cylinder { center, axis, radius } if !(point(center) && positive(*radius) && *axis < d) => {
                Err(format!(
                    "Cylinder needs a centre of {d} coordinates, an axis 0..{} and a radius > 0, got {center:?}, {axis}, {radius}",
                    d - 1
                ))
            }
            Shape::Shell { center, inner, outer }
                if !(point(center) && inner.is_finite() && *inner >= 0.0 && positive(*outer) && inner < outer) =>
            {
                Err(format!(
                    "Shell needs a centre of {d} coordinates and 0 ≤ inner < outer, got {center:?}, {inner}, {outer}"
                ))
            }
            Shape::Outside(s) => s.check(d),
            _ => Ok(()),
        }
    }
}

/// An analytic initial flow for a fluid block.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FlowProfile {
    /// The 2D Taylor–Green vortex (Taylor & Green 1937) on the block `[lo, lo + L]²` at t = 0:
    /// `u = −U cos(2πx/L) sin(2πy/L)`, `v = U sin(2πx/L) cos(2πy/L)`, with its pressure
    /// `p = −ρ0 U²/4 (cos(4πx/L) + cos(4πy/L))` (plus the background pressure) and the
    /// density of that pressure from the equation of state. Needs a square 2D block.
    TaylorGreen {
        /// The velocity amplitude `U` (m/s).
        u_max: f64,
    },
}

/// How a fluid block's particle masses are set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleMass {
    /// `m = ρ0 dx^d` for every particle (DualSPHysics' choice): a compressed (hydrostatic)
    /// particle then has a volume `m/ρ` smaller than its lattice cell.
    #[default]
    Rest,
    /// `m = ρ_init dx^d`: every particle's volume `m/ρ` is exactly its lattice cell, so the
    /// initial lattice is consistent with the initial density (the total mass is that of the
    /// compressed fluid filling the block).
    Lattice,
}

/// A wall made of boundary particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WallSpec {
    /// A container whose inner faces are the box `[lo, hi]`: `layers` layers of wall
    /// particles outside every face (not above the top if `open_top`, and not across the
    /// periodic axes of the domain: a tank periodic in x is a channel between two plates),
    /// on the lattice of the fluid blocks.
    Tank {
        /// Inner lower corner (m).
        lo: Vec<f64>,
        /// Inner upper corner (m).
        hi: Vec<f64>,
        /// Layers of particles (default 3; the kernel support must be covered).
        #[serde(default = "default_layers")]
        layers: usize,
        /// No lid (default true).
        #[serde(default = "default_true")]
        open_top: bool,
        /// Prescribed velocity (m/s, default 0).
        #[serde(default)]
        velocity: Vec<f64>,
        /// A fixed wall temperature (K) conducting with the material's k; none: adiabatic.
        #[serde(default)]
        temperature: Option<f64>,
    },
    /// A solid box `[lo, hi]` of wall particles (or the part of it inside `shape`: a ball
    /// obstacle, a cylinder, a round container as a `Shell`).
    Box {
        /// Lower corner (m).
        lo: Vec<f64>,
        /// Upper corner (m).
        hi: Vec<f64>,
        /// Prescribed velocity (m/s, default 0).
        #[serde(default)]
        velocity: Vec<f64>,
        /// A fixed wall temperature (K) conducting with the material's k; none: adiabatic.
        #[serde(default)]
        temperature: Option<f64>,
        /// Keep only the lattice points inside this shape (default: the whole box).
        #[serde(default)]
        shape: Option<Shape>,
    },
    /// One wall particle at each point of a CSV or VTK point file (see [`crate::points`];
    /// relative to the scene file). Give at least as many layers as the kernel support needs.
    Points {
        /// The point file.
        file: String,
        /// Prescribed velocity (m/s, default 0).
        #[serde(default)]
        velocity: Vec<f64>,
        /// A fixed wall temperature (K); none: adiabatic.
        #[serde(default)]
        temperature: Option<f64>,
    },
}

/// A physics plugin and its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PluginSpec {
    /// Density by summation.
    SummationDensity,
    /// Continuity equation with density diffusion (default Fourtakas δ = 0.1).
    Continuity {
        /// The diffusion term.
        #[serde(default)]
        diffusion: DensityDiffusion,
    },
    /// The material's equation of state.
    EquationOfState,
    /// Symmetric pressure force.
    PressureForce,
    /// Laminar viscosity `ν∇²v` with the material's `nu` (Morris 1997 or Monaghan 2005 form).
    LaminarViscosity {
        /// The discrete form (default Morris).
        #[serde(default)]
        form: ViscosityForm,
    },
    /// δ⁺-SPH particle shifting (Sun et al. 2017): advection with `v + δv`, the reference
    /// speed `U` being the material's `expected_max_speed` (else c0/10).
    Shifting {
        /// The coefficient of `h U` (default 4).
        #[serde(default = "default_shift_coefficient")]
        coefficient: f64,
        /// The largest shift per step, as a fraction of h (default 0.05).
        #[serde(default = "default_max_shift")]
        max_shift: f64,
    },
    /// The transport-velocity formulation (Adami, Hu & Adams 2013).
    TransportVelocity {
        /// The background pressure p_b (Pa; default 10 ρ0 c0²: the literature value ρ0 c0² measured too weak here, see docs/validation.md).
        #[serde(default)]
        background_pressure: Option<f64>,
    },
    /// Monaghan artificial viscosity.
    ArtificialViscosity {
        /// α.
        alpha: f64,
        /// β (default 0).
        #[serde(default)]
        beta: f64,
    },
    /// The body force `gravity`.
    BodyForce,
    /// Surface tension with the material's σ.
    SurfaceTension {
        /// The model (default Csf).
        #[serde(default)]
        model: SurfaceTensionModel,
    },
    /// Heat conduction (Cleary & Monaghan 1999) with the material's / blocks' k and c_p.
    HeatConduction,
    /// Boussinesq buoyancy `−β (T − T0) g`.
    Buoyancy {
        /// Thermal expansion coefficient β (1/K).
        beta: f64,
        /// Reference temperature T0 (K).
        t0: f64,
    },
    /// Adami 2012 generalised walls.
    AdamiWall,
    /// Dynamic boundary particles.
    DynamicBoundary,
    /// Damped relaxation `dv/dt −= v/τ` while `t < until` (settling an initial state).
    Damping {
        /// The damping time τ (s).
        tau: f64,
        /// Damping stops at this time (s).
        until: f64,
    },
}

/// Output frames.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Simulated time between frames (s, default 0.1).
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// Frame format (default Vtk).
    #[serde(default)]
    pub format: OutputFormat,
    /// Simulated time between probe samples (s, default 0.01).
    #[serde(default = "default_probe_interval")]
    pub probe_interval: f64,
}

fn default_probe_interval() -> f64 {
    0.01
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self { interval: default_interval(), format: OutputFormat::Vtk, probe_interval: default_probe_interval() }
    }
}

/// Frame format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum OutputFormat {
    /// VTK XML PolyData frames (`frame_NNNNN.vtp`, every field in the store) and a `run.pvd`
    /// collection with their times, for ParaView; walls once in `walls.vtp`.
    #[default]
    Vtk,
    /// One CSV file per frame (id, kind, position, velocity, density, pressure[, T]); walls once
    /// in `walls.csv`.
    Csv,
    /// No frames.
    None,
}

/// The surface-tension model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum SurfaceTensionModel {
    /// Continuum surface force (Brackbill et al. 1992; Morris 2000) on the colour interface.
    #[default]
    Csf,
    /// Cohesion + curvature pair forces (Akinci et al. 2013, as in SPlisHSPlasH), with γ
    /// calibrated from σ, and wall adhesion.
    Akinci {
        /// Fluid–wall work of adhesion in units of 2σ: contact angle `cos θ = 2·adhesion − 1`
        /// (0 does not wet, 0.5 gives 90°, 1 wets completely). Default 0.
        #[serde(default)]
        adhesion: f64,
    },
}
