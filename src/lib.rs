//! # dlst — double-layer shaking table model
//!
//! A Rust implementation of the double-layer shaking table (DLST) and of a conventional
//! electrohydraulic shaking table (EHST) of Pan, Guo, Kang, Wang & Han (2022), following the
//! project's agreed model `docs/MODEL.md` (referred to as "docs/MODEL.md §n" in the docs).
//!
//! Layers, from the input to the output (see `docs/ARCHITECTURE.md`):
//! records → signals → control design → plant → metrics.
//! The physics layers know nothing about FMI.
//!
//! ```
//! use dlst::case::run_case;
//! use dlst::params::{Layout, Params};
//! use dlst::signal::SignalParams;
//!
//! // The built-in synthetic record, scaled to 8 m/s² and compressed 5 times, on the default DLST
//! // (strategy 1) and on the conventional table.
//! let record = dlst::synthetic::default_record();
//! let dlst = run_case(&Params::default(), &SignalParams::default(), &record)?;
//! let ehst = run_case(&Params { layout: Layout::Ehst, ..Params::default() }, &SignalParams::default(), &record)?;
//! assert!(dlst.metrics.e_table < ehst.metrics.e_table, "the upper table tracks the high frequencies");
//! assert!(dlst.metrics.max_u_lower < 0.25, "within the lower actuator's stroke");
//! # Ok::<(), dlst::case::CaseError>(())
//! ```
//!
//! Step by step, as the FMU does it (the result does not depend on how the run is cut into steps):
//!
//! ```
//! use dlst::design::design;
//! use dlst::params::Params;
//! use dlst::plant::Output;
//! use dlst::signal::{Reference, SignalParams};
//! use dlst::sim::{Excitation, Simulation};
//! use std::sync::Arc;
//!
//! let p = Params::default();
//! let reference = Reference::from_record(&dlst::synthetic::default_record(), &SignalParams::default()).unwrap();
//! let shared = Arc::new(reference);
//! let run = |h: f64, steps: usize| {
//!     let mut sim = Simulation::new(&p, &design(&p).unwrap(), Excitation::Record(shared.clone()));
//!     for _ in 0..steps {
//!         sim.advance(h);
//!     }
//!     sim.output(Output::TableU)
//! };
//! let (a, b) = (run(1e-3, 1000), run(0.25, 4)); // one second either way
//! assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-6));
//! ```

pub mod capacity;
pub mod case;
pub mod choice;
pub mod config;
pub mod design;
pub mod eng;
mod fft;
pub mod files;
pub mod fmi;
pub mod hydraulics;
pub mod identify;
pub mod iterate;
pub mod lti;
pub mod metrics;
pub mod params;
pub mod plant;
pub mod records;
pub mod settings;
pub mod signal;
pub mod sim;
pub mod spectrum;
pub mod synthetic;

// The FMI 2.0 C entry points of DLST.so, generated once for the DLST model.
export_fmi2!(crate::fmi::dlst::DlstFmu);
