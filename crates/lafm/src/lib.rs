//! lafm: Latent Action Guided Flow Matching policies (LAFM, FM, FM+LAC) in Rust on candle.
//!
//! Data path, top to bottom: [`data`] (dataset → batch) → [`policy::encoder`] → [`policy::priors`]
//! → [`policy::flow`] → [`policy::dit`] → loss ([`policy::Policy::loss`]); [`train`] runs it.

pub mod bench;
pub mod config;
pub mod data;
pub mod eval;
pub mod export;
pub mod lam;
pub mod nn;
pub mod policy;
pub mod quickstart;
pub mod serve;
pub mod text;
pub mod train;
pub mod viz;
