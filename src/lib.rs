//! # cemdem
//!
//! A 2D bonded discrete-element toolkit for the fatigue of cement-treated pavement bases,
//! after Nguyen, Bui, Kodikara et al. (Monash, 2017–2019): poly-disperse discs packed to the
//! aggregate grading, bonded by a damage–plasticity cohesive contact, loaded in a virtual
//! four-point-bending test.
//!
//! Data flow: [`scene`] → [`specimen::generate`] → [`solver::Solver`] driven by a
//! [`lab`] test → [`lab::MonotonicResult`] → [`report`] and [`output`];
//! [`lab::run_monotonic_scene`] chains them; [`ensemble`] runs many re-packed specimens and
//! turns their scatter into statistics; [`calibrate`] fits the material to lab data.

#![warn(missing_docs)]
// Structure-of-arrays kernels index several arrays by the same disc or bond id.
#![allow(clippy::needless_range_loop)]

pub mod calibrate;
pub mod cli;
pub mod cluster;
pub mod design;
pub mod ensemble;
pub mod error;
pub mod fingerprint;
pub mod lab;
pub mod output;
pub mod report;
pub mod scene;
pub mod solver;
pub mod specimen;
pub mod study;
