//! # rollgrasp-sim: scenes, sensors and simulated data
//!
//! The top library layer below the command line. A [`Scene`] is the whole description of an
//! experiment as a RON file: the object's and the fingers' shapes, the contacts at `t = 0`,
//! the motion, the sensing plan and the grasp settings. Parsing it checks only its syntax;
//! [`Scene::build`] checks every value once and gives the [`Experiment`] (the built hand, the
//! sample times, the settings) that everything else takes. [`simulate`] runs its sensing phase
//! on the exact configurations of the kinematics layer and returns what the sensors read
//! ([`Measurements`]: tactile readings wrapped into each finger's perimeter, finger rotations
//! since the first sample, measured finger offsets, seeded Gaussian noise) and what really
//! happened ([`Truth`]: every position unwrapped). Both are RON files. [`run_procedure`] runs
//! the paper's whole procedure as a sequence of stages that the [`procedure`] module also
//! offers one by one; [`sense_until_certain`] senses until the online localizer is sure.
//!
//! ## Design
//!
//! * Errors ([`SimError`], [`ProcedureError`]) name the file, and for a parse error the line
//!   and column, for a bad value the field (`sensing.interval`, `fingers.1`), for a failed
//!   motion the time and the finger; each has a stable machine-readable `code()`. Scene
//!   parsing is strict (unknown and missing fields are errors); checking the values is a
//!   separate step ([`Scene::build`]) because `localize` needs a scene's shapes only.
//! * Noise comes from a ChaCha8 generator seeded by the scene, so a scene file always gives the
//!   same bytes: the checked-in fixtures are regenerated and compared byte for byte.
//! * The library reads files ([`read_text`], [`Scene::load`]) but writes none: the RON
//!   text of every output comes from `to_ron_string`, and the command line writes it.
//! * Modules, each using only those before it: `error`, `read`, `ronfmt`, `data`, `scene`,
//!   `sensing`, `simulate`, `online`, `procedure`. (A test reads the sources and keeps this
//!   true.)
//!
//! ## Example
//!
//! ```
//! use rollgrasp_sim::{Scene, simulate};
//!
//! let experiment = Scene::parse(
//!     r#"Scene(
//!         name: "ellipse",
//!         object: Ellipse(a: 2.0, b: 1.2),
//!         fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),
//!         initial: (s: 1.0, s_bar: 5.5, u: 0.0, u_bar: 0.0),
//!         motion: Prescribed(
//!             omega: Constant(0.5), omega_bar: Constant(0.8), omega_object: Constant(-0.2),
//!         ),
//!         sensing: (duration: 1.0, interval: 0.25, noise: (u: 0.0, theta: 0.0), seed: 1),
//!     )"#,
//!     "example",
//! )?
//! .build("example")?;
//! let out = simulate(&experiment)?;
//! // Samples at t = 0, 0.25, ..., 1.0; rotations are counted from the first one.
//! assert_eq!(out.measurements.samples.len(), 5);
//! assert_eq!(out.measurements.samples[0].theta, 0.0);
//! assert!((out.measurements.samples[4].theta - 0.5).abs() < 1e-12);
//! # Ok::<(), rollgrasp_sim::SimError>(())
//! ```

#![deny(missing_docs)]

mod data;
mod error;
pub mod online;
pub mod procedure;
mod read;
mod ronfmt;
mod scene;
mod sensing;
mod simulate;

pub use data::{MeasurementSample, Measurements, Truth, TruthSample};
pub use error::{SimError, sensing_advice};
pub use online::{OnlineError, OnlineRun, StopOptions, sense_until_certain};
pub use procedure::{
    ControlRun, ControlStep, Outcome, ProcedureError, ProcedureOptions, RandomGuess, SensingRun,
    SensingStop, Stage, Timings, equivalents, kind_name, pair_distance, run_procedure,
    symmetry_order,
};
pub use read::read_text;
pub use scene::{Experiment, GraspSettings, Noise, SCENE_PERIMETERS, Scene, Sensing};
pub use sensing::{SensorWarning, add_offsets, sense, truth};
pub use simulate::{Rolled, SimulationOutput, roll, simulate};
